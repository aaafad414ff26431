"""One set of input limits: the library, the CLI and the service refuse the same gazes, for the same reason."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import allocator
from allocator import GazeError
from allocator.geometry import GAZE_LIMIT_DEG, GAZE_LIMIT_REASON, gaze_rotations
from allocator.cli import main

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    from fastapi.testclient import TestClient


def test_limit_is_the_physiological_range():
    assert GAZE_LIMIT_DEG == 50.0
    assert f"±{GAZE_LIMIT_DEG:g}°" in GAZE_LIMIT_REASON and "oculomotor range" in GAZE_LIMIT_REASON


@pytest.mark.parametrize("gaze,field", [
    ({"horizontal_deg": 50.5, "vertical_deg": 0.0}, "gaze.horizontal_deg"),
    ({"horizontal_deg": 0.0, "vertical_deg": -60.0}, "gaze.vertical_deg"),
    ({"rotation_vector_deg": [0.0, 0.0, 55.0]}, "gaze.rotation_vector_deg"),
    ({"matrix": Rotation.from_rotvec([0, 0, 55.0], degrees=True).as_matrix().tolist()}, "gaze.matrix"),
])
def test_library_refuses_beyond_the_limit_with_the_reason(gaze, field):
    with pytest.raises(GazeError) as e:
        allocator.allocate([1.0, 0.0, 0.0], gaze=gaze)
    assert e.value.field == field
    assert GAZE_LIMIT_REASON in str(e.value)


def test_library_accepts_the_limit_itself():
    for gaze in ({"horizontal_deg": 50.0, "vertical_deg": -50.0}, {"rotation_vector_deg": [0.0, 0.0, 50.0]},
                 {"matrix": Rotation.from_rotvec([0, 50.0, 0], degrees=True).as_matrix().tolist()}):
        assert allocator.allocate([1.0, 0.0, 0.0], gaze=gaze).status in allocator.STATUSES
    R = Rotation.from_rotvec([[0, 0, 60.0]], degrees=True).as_matrix()
    with pytest.raises(GazeError, match="rotation angle is 60°"):
        gaze_rotations(R)
    with pytest.raises(GazeError):
        gaze_rotations(np.array([[0.0, 80.0]]))


def test_cli_refuses_what_the_service_refuses(capsys):
    assert main(["allocate", "--torque", "1", "0", "0", "--gaze", "60", "0"]) == 2
    err = capsys.readouterr().err
    assert "gaze.horizontal_deg" in err and GAZE_LIMIT_REASON in err
    assert main(["allocate", "--torque", "1", "0", "0", "--gaze", "50", "0", "--json"]) == 0


def test_service_uses_the_same_limit_and_reason():
    from service.app import create_app
    from service.settings import Settings

    client = TestClient(create_app(Settings(api_token=None)))
    ok = client.post("/v1/allocate", json={"torque": [1, 0, 0], "gaze": {"horizontal_deg": 50, "vertical_deg": 0}})
    assert ok.status_code == 200
    bad = client.post("/v1/allocate", json={"torque": [1, 0, 0], "gaze": {"horizontal_deg": 60, "vertical_deg": 0}})
    assert bad.status_code == 422 and GAZE_LIMIT_REASON in bad.text
    rot = client.post("/v1/allocate", json={"torque": [1, 0, 0], "gaze": {"rotation_vector_deg": [0, 0, 55]}})
    assert rot.status_code == 422 and GAZE_LIMIT_REASON in rot.text
