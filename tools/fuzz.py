"""``make fuzz``: a longer schemathesis run than the one in ``make test``, against a real uvicorn.

Starts ``uvicorn service.app:create_app --factory`` on a free 127.0.0.1 port (with a bearer token,
as ``tests/service`` does), runs schemathesis's engine over every operation of the spec it serves
(examples, coverage and fuzzing phases; positive and negative data; fixed seed; at most
``--examples`` generated cases per operation and phase), prints a summary per operation and exits 1
on any server error (5xx), schema violation or other failed check.

    .venv/bin/python -m tools.fuzz [--examples 300] [--seed 20200410 [--seed 7 ...]]
    .venv/bin/python -m tools.fuzz --attacks [NAME ...]

``--attacks`` runs issue 21's attack shapes instead (:mod:`tools.attacks`: inline models of 7–16
muscles × every strategy and criterion, tiny torques against an independent solve, pipelined
WebSocket floods, concurrent big bodies, whole-horizon sequences, recordings, temporal streams), each
with its 5xx count, worst /healthz latency, memory growth and wrong-but-optimal count.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from collections import Counter, defaultdict
from pathlib import Path

import httpx
import schemathesis
from schemathesis import engine
from schemathesis.config import SchemathesisConfig
from schemathesis.engine import Status, events

from tests.service.conftest import start_live_server

DEFAULT_EXAMPLES = 300
DEFAULT_SEED = 20200410


def run(url: str, headers: dict[str, str], *, examples: int, seed: int) -> tuple[dict, list[str]]:
    """Fuzz ``url``; returns ({operation: Counter of response status classes and scenario outcomes}, failures)."""
    config = SchemathesisConfig.from_dict({
        "seed": seed,
        "headers": headers,
        "generation": {"max-examples": examples, "mode": "all"},
        "phases": {"stateful": {"enabled": False}},
        # A schema-valid request can still be refused with 422 by a rule the schema cannot state
        # (gazes as long as torques, lower ≤ upper, geometry checks): that check does not apply.
        "checks": {"positive_data_acceptance": {"enabled": False}},
    })
    schema = schemathesis.openapi.from_url(f"{url}/openapi.json", config=config)
    per_op: dict[str, Counter] = defaultdict(Counter)
    failures: list[str] = []
    for event in engine.from_schema(schema).execute():
        if isinstance(event, events.ScenarioFinished):
            rec = event.recorder
            stats = per_op[rec.label]
            stats[f"scenario_{event.status.value}"] += 1
            for interaction in rec.interactions.values():
                if interaction.response is not None:
                    stats[f"{interaction.response.status_code // 100}xx"] += 1
                else:
                    stats["no_response"] += 1
            for checks in rec.checks.values():
                for check in checks:
                    if check.status == Status.FAILURE:
                        info = check.failure_info
                        stats[f"failed:{check.name}"] += 1
                        failures.append(f"{rec.label}: {check.name}: {info.failure.title if info else ''}"
                                        f"\n  {info.code_sample if info else ''}")
        elif isinstance(event, (events.NonFatalError, events.FatalError)):
            failures.append(f"engine error: {getattr(event, 'info', None) or getattr(event, 'exception', None)}")
    return per_op, failures


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--examples", type=int, default=DEFAULT_EXAMPLES, help="max generated cases per operation and phase")
    p.add_argument("--seed", type=int, action="append",
                   help=f"seed of one run; repeat for several runs, each against a fresh server (default {DEFAULT_SEED})")
    p.add_argument("--attacks", nargs="*", metavar="NAME",
                   help="run issue 21's attacks (all, or the ones named: see tools/attacks.py) instead of schemathesis")
    args = p.parse_args(argv)
    if args.attacks is not None:
        from tools.attacks import run_attacks

        return run_attacks(args.attacks)
    seeds = args.seed or [DEFAULT_SEED]
    results = [_one(args.examples, seed) for seed in seeds]
    print(f"fuzz: {len(seeds)} seed(s) {', '.join(map(str, seeds))}: "
          f"{'OK' if all(r == 0 for r in results) else 'FAILED'}")
    return 0 if all(r == 0 for r in results) else 1


def _one(examples: int, seed: int) -> int:
    args = argparse.Namespace(examples=examples, seed=seed)
    with tempfile.TemporaryDirectory() as tmp:
        server = start_live_server(Path(tmp))
        try:
            t0 = time.monotonic()
            per_op, failures = run(server.url, server.headers, examples=args.examples, seed=args.seed)
            elapsed = time.monotonic() - t0
            spec_ops = {f"{m.upper()} {path}" for path, ops in
                        httpx.get(f"{server.url}/openapi.json").json()["paths"].items() for m in ops}
        finally:
            code = server.stop()
        log = server.log()
    total = Counter()
    print(f"schemathesis {schemathesis.__version__ if hasattr(schemathesis, '__version__') else ''}: "
          f"seed {args.seed}, at most {args.examples} examples per operation and phase, {elapsed:.0f} s")
    print(f"{'operation':28} {'requests':>8} {'2xx':>6} {'4xx':>6} {'5xx':>5}  failed checks")
    for op in sorted(spec_ops | set(per_op)):
        s = per_op.get(op, Counter())
        total.update(s)
        n = s["2xx"] + s["4xx"] + s["5xx"] + s["no_response"] + s["1xx"] + s["3xx"]
        bad = ", ".join(f"{k[7:]}×{v}" for k, v in s.items() if k.startswith("failed:")) or "-"
        print(f"{op:28} {n:8d} {s['2xx']:6d} {s['4xx']:6d} {s['5xx']:5d}  {bad}")
    violations = sum(v for k, v in total.items() if k == "failed:response_schema_conformance")
    untested = sorted(spec_ops - set(per_op))
    print(f"total: {sum(total[k] for k in ('1xx', '2xx', '3xx', '4xx', '5xx', 'no_response'))} requests, "
          f"{total['5xx']} server errors, {violations} schema violations, {len(failures)} failed checks, "
          f"{len(untested)} untested operations; server exit {code}, "
          f"{'no traceback' if 'Traceback' not in log else 'TRACEBACK in the server log'}")
    for f in failures[:30]:
        print("FAIL", f)
    ok = not failures and total["5xx"] == 0 and not untested and "Traceback" not in log and code == 0
    print("fuzz: OK" if ok else "fuzz: FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
