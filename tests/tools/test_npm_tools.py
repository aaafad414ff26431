"""tools/npm_tools.py: why the npm tools are unavailable, in one sentence (the skip message of the
TypeScript-client and Redocly tests)."""

from __future__ import annotations

from tools.npm_tools import failure_reason

# The tail of what `npm ci` prints when the registry refuses the connection (npm 10).
UNREACHABLE = """npm error code ECONNREFUSED
npm error syscall connect
npm error errno ECONNREFUSED
npm error FetchError: request to http://127.0.0.1:9/@redocly%2fcli failed, reason: connect ECONNREFUSED 127.0.0.1:9
npm error     at ClientRequest.<anonymous> (/usr/share/nodejs/minipass-fetch/lib/index.js:130:14)
npm error   code: 'ECONNREFUSED',
npm error A complete log of this run can be found in: /root/.npm/_logs/x-debug-0.log
"""


def test_an_unreachable_registry_is_named_as_such(monkeypatch):
    monkeypatch.setenv("npm_config_registry", "http://127.0.0.1:9/")
    why = failure_reason(1, UNREACHABLE)
    assert why.startswith("the npm registry (http://127.0.0.1:9/) is not reachable") and "ECONNREFUSED" in why


def test_other_failures_keep_npm_s_words_without_the_stack():
    why = failure_reason(1, "npm error code EUSAGE\nnpm error     at foo (x.js:1:1)\nnpm error `npm ci` can only "
                            "install with an existing package-lock.json\n")
    assert why.startswith("npm ci failed (1): code EUSAGE") and "package-lock.json" in why and "x.js" not in why
