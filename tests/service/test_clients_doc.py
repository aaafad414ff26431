"""The request bodies docs/clients.md shows for MATLAB and R match the spec and the server: each is
valid against its operation's request schema (a body without ``strategy`` as the ``nonnegative_qp``
member, which is what the server takes it for) and answered 200 by the app."""

from __future__ import annotations

import json
import re
from pathlib import Path

from jsonschema import Draft202012Validator

from allocator.formulations import DEFAULT_STRATEGY

DOC = Path(__file__).resolve().parents[2] / "docs" / "clients.md"
BODY = re.compile(r"<!-- body: (POST|GET) (\S+) -->\n```json\n(.*?)\n```", re.S)


def test_every_documented_body_matches_the_spec_and_the_server(client):
    spec = client.get("/openapi.json").json()
    bodies = BODY.findall(DOC.read_text(encoding="utf-8"))
    assert len(bodies) >= 3
    for method, path, text in bodies:
        body = json.loads(text)
        schema = spec["paths"][path][method.lower()]["requestBody"]["content"]["application/json"]["schema"]
        as_published = {"strategy": DEFAULT_STRATEGY, **body}
        errors = [e.message for e in Draft202012Validator({**schema, "components": spec["components"]})
                  .iter_errors(as_published)]
        assert not errors, (path, body, errors)
        r = client.post(path, json=body)
        assert r.status_code == 200, (path, body, r.text)
