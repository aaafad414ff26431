"""Call the HTTP service from another tool: nothing but the Python standard library (urllib, json).

Start the service first (`make serve`, or the container: examples/container_run.sh), then:

    python3 examples/http_client.py                        # http://127.0.0.1:8000
    python3 examples/http_client.py http://host:8000       # another server
    API_TOKEN=s3cret python3 examples/http_client.py       # a server started with API_TOKEN

What it does, as a lab tool would: checks `/healthz`, allocates one torque at a gaze
(`POST /v1/allocate`), then a gaze sweep in one call (`POST /v1/allocate/batch` with compact
`gazes_deg`), and prints each muscle's tension (N). Units: torques N·mm in the head frame
(+x elevation, +y extorsion, +z adduction for a right eye), gazes Fick degrees, times s.
An error answer (4xx) is printed as the service words it (`error`, `message`) and ends the script
with status 1. The same calls from MATLAB, R or a generated client: docs/clients.md.
"""

from __future__ import annotations

import json
import os
import sys
import urllib.error
import urllib.request


def call(base: str, path: str, body: dict | None = None) -> dict:
    """GET (no body) or POST JSON to ``base + path``; the decoded JSON answer. HTTP errors raise
    :class:`SystemExit` with the service's own message."""
    headers = {"Content-Type": "application/json", "Accept": "application/json"}
    if os.environ.get("API_TOKEN"):
        headers["Authorization"] = f"Bearer {os.environ['API_TOKEN']}"
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(base.rstrip("/") + path, data=data, headers=headers,
                                 method="GET" if body is None else "POST")
    try:
        with urllib.request.urlopen(req, timeout=60) as resp:
            return json.load(resp)
    except urllib.error.HTTPError as exc:
        err = json.load(exc)
        raise SystemExit(f"{path}: HTTP {exc.code} {err.get('error')}: {err.get('message')}") from None


def main(base: str = "http://127.0.0.1:8000") -> int:
    health = call(base, "/healthz")
    print(f"service {base}: {health['status']}")

    one = call(base, "/v1/allocate", {"torque": [0, 0, 10], "gaze": {"horizontal_deg": 15, "vertical_deg": -5}})
    print(f"10 N·mm adduction at h = 15°, v = -5°: {one['status']}, active {', '.join(one['active'])}")
    print("  " + "  ".join(f"{m} {t:.4f}" for m, t in one["tensions"].items()) + "  (N)")

    # The torque holding each gaze of a horizontal sweep would come from your own model; here a fixed
    # 5 N·mm abduction (-z) at every gaze of the sweep, in one batch call.
    sweep = [-20, -10, 0, 10, 20]
    batch = call(base, "/v1/allocate/batch", {"torques": [[0, 0, -5]] * len(sweep),
                                              "gazes_deg": [[h, 0] for h in sweep]})
    print(f"5 N·mm abduction along a horizontal sweep ({batch['n']} rows, {batch['strategy']}):")
    print("  h (deg)  " + "  ".join(f"{m:>6}" for m in batch["muscles"]) + "  status")
    for h, row, status in zip(sweep, batch["tensions"], batch["status"]):
        print(f"  {h:+7d}  " + "  ".join(f"{t:6.4f}" for t in row) + f"  {status}")
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:2]))
