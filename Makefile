# Every target sets up .venv itself (Python 3.11+), so a fresh clone needs only python3 and make.
PY ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed-stamp
HOST ?= 127.0.0.1
PORT ?= 8000
WORKERS ?= 1
export HOST PORT WORKERS

.PHONY: install test serve openapi npm-tools bench fuzz load audit clean

$(STAMP): pyproject.toml requirements.lock
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --disable-pip-version-check -U pip
	$(BIN)/python -m pip install -q --disable-pip-version-check -c requirements.lock -e '.[test]'
	# The engine's numba kernels compiled now (10-30 s, said on the terminal), not on first use.
	$(BIN)/python -m allocator.solvers
	touch $(STAMP)

install: $(STAMP)

test: $(STAMP)
	$(BIN)/python -m pytest

# python -m service checks every variable first: a bad one (PORT=abc) stops with one line naming it.
serve: $(STAMP)
	$(BIN)/python -m service

# Generated data, one command: the example requests are run through the app (service/openapi_examples/*.json,
# every endpoint, hold included), then the spec that embeds them (openapi/openapi.json), then the
# AsyncAPI document of /v1/stream that shares its schemas (openapi/asyncapi.json). Tests fail when any
# is stale (tests/service/test_examples_drift.py, test_service_openapi.py, test_asyncapi.py).
openapi: $(STAMP)
	$(BIN)/python -m service.examples
	$(BIN)/python -m service.openapi openapi/openapi.json
	$(BIN)/python -m service.asyncapi openapi/asyncapi.json

# The pinned npm tools of the client and spec-lint tests (tools/npm/, into .cache/npm-tools; docs/clients.md).
npm-tools: $(STAMP)
	$(BIN)/python -m tools.npm_tools

# Side-by-side benchmark (a few minutes; loopback HTTP only): writes benchmarks/results.md and .json.
# BENCH_ARGS=--quick for a smoke run, --no-http to skip the service.
bench: $(STAMP)
	$(BIN)/python -m benchmarks $(BENCH_ARGS)

# Reliability (docs/reliability.md); all three talk to a uvicorn on 127.0.0.1 only.
# A longer schemathesis run than make test's (a few minutes): FUZZ_ARGS="--examples 300 --seed 1".
fuzz: $(STAMP)
	$(BIN)/python -m tools.fuzz $(FUZZ_ARGS)

# Bounded load test (about 4 minutes on 2 CPUs): LOAD_ARGS="--requests 20000 --concurrency 32".
load: $(STAMP)
	$(BIN)/python -m tools.load $(LOAD_ARGS)

# pip-audit over requirements.lock (needs PyPI's vulnerability service). Exit 75 when the audit
# could not be done; AUDIT_UNAVAILABLE_OK=1 (set by .ci/run) turns that into a warning.
$(VENV)/.audit-stamp: $(STAMP)
	$(BIN)/python -m pip install -q --disable-pip-version-check -c requirements.lock pip-audit
	touch $@

audit: $(VENV)/.audit-stamp
	$(BIN)/python -m tools.audit

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis build *.egg-info .cache/npm-tools
