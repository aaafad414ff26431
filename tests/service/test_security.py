"""Security: the bearer token (constant-time comparison, odd headers), CORS off unless configured,
no internals in any error body, the request-size limit on every POST endpoint."""

from __future__ import annotations

import pytest

import allocator
from service import dependencies

from .conftest import make_client
from .test_bad_inputs import LEAK

TOKEN = "s3cret-Token_with.punctuation~42"
POSTS = {
    "/v1/allocate": {"torque": [1, 0, 0]},
    "/v1/allocate/batch": {"torques": [[1, 0, 0]]},
    "/v1/compare": {"torques": [[1, 0, 0]]},
    "/v1/hold": {"gaze": {"horizontal_deg": 5, "vertical_deg": 0}},
}


def test_token_is_compared_with_compare_digest(monkeypatch):
    calls = []
    real = dependencies.secrets.compare_digest

    def spy(a, b):
        calls.append((a, b))
        return real(a, b)

    monkeypatch.setattr(dependencies.secrets, "compare_digest", spy)
    c = make_client(api_token=TOKEN)
    assert c.get("/v1/strategies", headers={"Authorization": "Bearer wrong"}).status_code == 401
    assert c.get("/v1/strategies", headers={"Authorization": f"Bearer {TOKEN}"}).status_code == 200
    assert calls == [(b"wrong", TOKEN.encode()), (TOKEN.encode(), TOKEN.encode())]


@pytest.mark.parametrize(
    "header",
    [b"", b"Bearer", b"Bearer ", b"bearer " + TOKEN[:-1].encode(), b"Token " + TOKEN.encode(),
     b"Bearer " + TOKEN.encode() + b"x", b"Bearer " + TOKEN[:-1].encode(), b"Bearer \xe9\xff\x00".replace(b"\x00", b""),
     b"Bearer " + b"A" * 8000],
    ids=["empty", "scheme_only", "scheme_space", "prefix", "other_scheme", "longer", "shorter", "latin1", "huge"],
)
def test_every_wrong_authorization_header_is_a_401_never_a_500(header):
    c = make_client(api_token=TOKEN)
    for path, body in POSTS.items():
        r = c.post(path, json=body, headers={"Authorization": header})
        assert r.status_code == 401, (path, r.text)
        assert r.json()["error"] == "unauthorized" and r.headers["www-authenticate"] == "Bearer"
        assert TOKEN not in r.text


def test_the_scheme_is_case_insensitive_and_the_right_token_passes():
    c = make_client(api_token=TOKEN)
    for scheme in ("Bearer", "bearer", "BEARER"):
        assert c.post("/v1/allocate", json={"torque": [1, 0, 0]},
                      headers={"Authorization": f"{scheme} {TOKEN}"}).status_code == 200


def test_cors_is_off_by_default():
    c = make_client()
    pre = {"Origin": "http://evil.test", "Access-Control-Request-Method": "POST",
           "Access-Control-Request-Headers": "content-type"}
    r = c.options("/v1/allocate", headers=pre)
    assert "access-control-allow-origin" not in r.headers and r.status_code == 405
    r = c.post("/v1/allocate", json={"torque": [1, 0, 0]}, headers={"Origin": "http://evil.test"})
    assert r.status_code == 200 and not any(h.startswith("access-control-") for h in r.headers)


def test_cors_allows_only_the_configured_origins():
    c = make_client(cors_origins=["http://lab.test"])
    pre = {"Access-Control-Request-Method": "POST", "Access-Control-Request-Headers": "authorization,content-type"}
    ok = c.options("/v1/allocate", headers={**pre, "Origin": "http://lab.test"})
    assert ok.status_code == 200 and ok.headers["access-control-allow-origin"] == "http://lab.test"
    assert "authorization" in ok.headers["access-control-allow-headers"].lower()
    bad = c.options("/v1/allocate", headers={**pre, "Origin": "http://evil.test"})
    assert bad.status_code == 400 and "access-control-allow-origin" not in bad.headers
    r = c.post("/v1/allocate", json={"torque": [1, 0, 0]}, headers={"Origin": "http://evil.test"})
    assert "access-control-allow-origin" not in r.headers
    # The limit's 413 carries the CORS header too, so a browser client can read why it was refused.
    small = make_client(cors_origins=["http://lab.test"], body_limit_bytes=1024)
    r = small.post("/v1/allocate/batch", json={"torques": [[1, 0, 0]] * 200}, headers={"Origin": "http://lab.test"})
    assert r.status_code == 413 and r.headers["access-control-allow-origin"] == "http://lab.test"


def test_no_traceback_or_path_in_a_500_whatever_the_exception_says(monkeypatch, solves_in_this_process):
    def boom(*args, **kwargs):
        raise OSError(2, "No such file", "/work/main/allocator/data/secret.json")

    monkeypatch.setattr(allocator, "allocate", boom)
    monkeypatch.setattr(allocator, "allocate_batch", boom)
    c = make_client()
    for path, body in POSTS.items():
        if path == "/v1/hold":
            continue  # hold calls its own module's function
        r = c.post(path, json=body)
        assert r.status_code == 500, r.text
        assert not LEAK.search(r.text) and "secret" not in r.text, r.text


def test_library_errors_do_not_carry_file_paths(client):
    # ModelError from a file names the path; the service never loads files from requests, so no
    # request can make it echo one. The closest thing, an unknown model name, echoes only the name.
    r = client.post("/v1/allocate", json={"torque": [1, 0, 0], "model": "../../etc/passwd"})
    assert r.status_code == 422 and not LEAK.search(r.text)
    assert "/etc/passwd" in r.text  # echoed as the rejected value, which is the client's own input
    r = client.get("/v1/model", params={"model": "/etc/passwd"})
    assert r.status_code == 422 and not LEAK.search(r.text)


@pytest.mark.parametrize("path", list(POSTS))
def test_every_post_endpoint_has_the_size_limit(path):
    c = make_client(body_limit_bytes=2048)
    r = c.post(path, content=b" " * 4096 + b"{}", headers={"content-type": "application/json"})
    assert r.status_code == 413 and r.json()["error"] == "body_too_large"
    assert c.post(path, json=POSTS[path]).status_code == 200


def test_bad_content_length_is_a_400():
    c = make_client()
    r = c.post("/v1/allocate", content=b'{"torque": [1, 0, 0]}',
               headers={"content-type": "application/json", "content-length": "abc"})
    assert r.status_code == 400 and "Content-Length" in r.json()["message"]
