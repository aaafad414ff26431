#!/usr/bin/env bash
# Smoke test of the container image: build it, run it on a free loopback port, poke it, stop it.
#
#   docker/smoke-test.sh                    # from anywhere; uses docker if its daemon answers, else podman
#   ENGINE=podman PULL=never docker/smoke-test.sh
#
# Environment:
#   ENGINE       docker | podman (default: the first whose daemon/storage answers, docker first)
#   IMAGE        tag to build (default eye-alloc-smoke:<pid>); removed afterwards unless KEEP_IMAGE=1
#   PULL         podman only: --pull policy for the build (default: podman's own, "missing");
#                CI without a registry sets PULL=never
#   BUILD_ARGS   extra arguments for the build, e.g. "--build-arg BASE_IMAGE=python:3.11-slim"
#   CACHE=1      podman only: keep the build's layer cache (faster rebuilds; default: keep nothing;
#                docker's BuildKit cache is the daemon's and always stays)
#   SKIP_BUILD=1 test an existing IMAGE instead of building it
#   READY_S      seconds to wait for /healthz after start (default 90)
#
# Checks: /healthz, the image's HEALTHCHECK command, /readyz, one POST /v1/allocate, one bad request (422),
# the server process (PID 1) runs as non-root and is uvicorn itself, and it exits 0 within 10 s of
# SIGTERM; then, hardened (--read-only --tmpfs /tmp --user 43210:0 --cap-drop ALL
# --security-opt no-new-privileges): /healthz, the kernels loaded from the build-time cache, a batch
# equal to the library's answer, and `eye-alloc compare` writing into a mounted volume. Prints build time and image size, removes the container (and the image it built), and
# ends with "N passed, N failed"; the exit status is 1 when anything failed.
set -uo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
IMAGE=${IMAGE:-eye-alloc-smoke:$$}
READY_S=${READY_S:-90}
STOP_LIMIT_S=10
container="eye-alloc-smoke-$$"
passed=0
failed=0
built=0

log() { printf 'smoke: %s\n' "$*"; }
ok() { passed=$((passed + 1)); printf 'PASS %s\n' "$*"; }
bad() { failed=$((failed + 1)); printf 'FAIL %s\n' "$*"; }
summary() { printf '%d passed, %d failed\n' "$passed" "$failed"; }

if [ -z "${ENGINE:-}" ]; then
  for candidate in docker podman; do
    if command -v "$candidate" >/dev/null 2>&1 && timeout 20 "$candidate" info >/dev/null 2>&1; then
      ENGINE=$candidate
      break
    fi
  done
fi
case "${ENGINE:-}" in
  docker | podman) ;;
  "") log "neither docker nor podman answers (try ENGINE=...)"; bad "container engine available"; summary; exit 1 ;;
  *) log "ENGINE must be docker or podman, not '$ENGINE'"; bad "container engine available"; summary; exit 1 ;;
esac
command -v python3 >/dev/null || { log "python3 is needed on the host for the HTTP checks"; bad "python3 on host"; summary; exit 1; }
log "engine: $ENGINE ($("$ENGINE" --version 2>/dev/null | head -1))"

errfile=$(mktemp)
cleanup() {
  rm -f "$errfile"
  "$ENGINE" rm -f "$container" >/dev/null 2>&1 || true
  if [ "$built" = 1 ] && [ "${KEEP_IMAGE:-0}" != 1 ]; then
    "$ENGINE" rmi -f "$IMAGE" >/dev/null 2>&1 || true
  fi
}
trap cleanup EXIT

# One HTTP request from the host; prints "<status> <body>" (status 000 when nothing answered).
http() { # method url [json-body]
  python3 - "$@" <<'PY'
import sys, urllib.request, urllib.error
method, url = sys.argv[1], sys.argv[2]
data = sys.argv[3].encode() if len(sys.argv) > 3 else None
req = urllib.request.Request(url, data=data, method=method, headers={"Content-Type": "application/json"})
try:
    with urllib.request.urlopen(req, timeout=10) as r:
        print(r.status, r.read().decode(errors="replace"))
except urllib.error.HTTPError as e:
    print(e.code, e.read().decode(errors="replace"))
except Exception as e:  # connection refused/reset while the server is starting
    print("000", type(e).__name__, e)
PY
}

# --- build -------------------------------------------------------------------------------------
if [ "${SKIP_BUILD:-0}" = 1 ]; then
  log "using existing image $IMAGE"
else
  build=("$ENGINE" build -f "$root/docker/Dockerfile" -t "$IMAGE")
  if [ "$ENGINE" = podman ]; then
    # Docker format, because the OCI image format has no HEALTHCHECK or STOPSIGNAL field.
    build+=(--format docker)
    # Without CACHE=1, keep no intermediate images, so nothing of the build outlives the test.
    [ "${CACHE:-0}" = 1 ] || build+=(--layers=false)
    [ -n "${PULL:-}" ] && build+=("--pull=$PULL")
  fi
  # shellcheck disable=SC2206  # BUILD_ARGS is a word list on purpose
  [ -n "${BUILD_ARGS:-}" ] && build+=(${BUILD_ARGS})
  log "${build[*]} $root"
  t0=$(date +%s)
  if "${build[@]}" "$root"; then
    built=1
    ok "image builds ($(($(date +%s) - t0)) s)"
  else
    bad "image builds"
    summary
    exit 1
  fi
fi
size=$("$ENGINE" image inspect --format '{{.Size}}' "$IMAGE" 2>/dev/null || echo 0)
log "image size: $((size / 1000000)) MB ($size bytes)"

# --- run ---------------------------------------------------------------------------------------
port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
base="http://127.0.0.1:$port"
log "run $IMAGE as $container on $base"
# stderr is kept aside: podman without systemd complains that it cannot schedule the HEALTHCHECK
# timer (harmless here; the check itself is run below).
if ! "$ENGINE" run -d --name "$container" -p "127.0.0.1:$port:8000" "$IMAGE" >/dev/null 2>"$errfile"; then
  sed 's/^/  | /' "$errfile"
  bad "container starts"
  summary
  exit 1
fi

ready=0
for _ in $(seq 1 "$READY_S"); do
  reply=$(http GET "$base/healthz")
  case "$reply" in 200\ *) ready=1; break ;; esac
  [ "$("$ENGINE" inspect --format '{{.State.Running}}' "$container" 2>/dev/null)" = true ] || break
  sleep 1
done
if [ "$ready" = 1 ]; then
  ok "GET /healthz -> 200: ${reply#200 }"
else
  bad "GET /healthz -> 200 within ${READY_S} s (last: $reply)"
  "$ENGINE" logs --tail 40 "$container" 2>&1 | sed 's/^/  | /'
fi

if [ "$ready" = 1 ]; then
  # The image's own HEALTHCHECK command, run inside the container exactly as the engine would.
  hc=$("$ENGINE" image inspect --format '{{json .Config.Healthcheck}}' "$IMAGE" 2>/dev/null)
  if python3 -c 'import json, sys; t = (json.loads(sys.argv[1]) or {}).get("Test") or []; sys.exit(0 if t[:1] == ["CMD"] else 1)' "$hc" 2>/dev/null; then
    mapfile -t hc_cmd < <(python3 -c 'import json, sys; print("\n".join(json.loads(sys.argv[1])["Test"][1:]))' "$hc")
    if "$ENGINE" exec "$container" "${hc_cmd[@]}"; then
      ok "image HEALTHCHECK command succeeds in the container"
    else
      bad "image HEALTHCHECK command succeeds in the container"
    fi
  else
    bad "image has an exec-form HEALTHCHECK (got: $hc)"
  fi

  # Readiness: the model is loaded and every solver backend imports inside the image.
  reply=$(http GET "$base/readyz")
  if [ "${reply%% *}" = 200 ] && python3 -c '
import json, sys
body = json.loads(sys.argv[1])
assert body.get("unavailable_backends") == [], body
' "${reply#* }" 2>/dev/null; then
    ok "GET /readyz -> 200, no backend unavailable"
  else
    bad "GET /readyz -> 200, no backend unavailable (got: ${reply:0:400})"
  fi

  # One allocation: 10 N*mm about +x (elevation) at primary gaze is attainable, so it must come back
  # optimal with six non-negative forces keyed by muscle name and no residual torque.
  reply=$(http POST "$base/v1/allocate" '{"torque": [10.0, 0.0, 0.0]}')
  if [ "${reply%% *}" = 200 ] && python3 -c '
import json, sys
body = json.loads(sys.argv[1])
forces = body["forces"]
assert sorted(forces) == sorted(["LR", "MR", "SR", "IR", "SO", "IO"]), forces
assert all(v >= 0 for v in forces.values()), forces
assert body["status"] == "optimal" and body["residual_norm"] < 1e-6, body
' "${reply#* }"; then
    ok "POST /v1/allocate -> 200, optimal, six non-negative forces by muscle"
  else
    bad "POST /v1/allocate -> 200, optimal, six non-negative forces by muscle (got: ${reply:0:400})"
  fi

  # The compiled kernels came from the image's build-time cache (copied to a writable directory), not
  # a compile at start-up: each worker logs how long loading them took and how many it compiled. The
  # check is the count (a recompile is the failure); the time is reported, and fails only beyond
  # KERNEL_LOAD_MAX_S (60 s), which a loaded machine also meets: issue 21 measured 8.2 s for the load
  # while other work ran, against the former bound of 5 s.
  kernel_lines=$("$ENGINE" logs "$container" 2>&1 | grep 'compiled kernels ready in')
  loads=$(sed -n 's/.*compiled kernels ready in \([0-9.]*\) s.*/\1/p' <<<"$kernel_lines")
  if [ -n "$loads" ] && ! grep -qv ' 0 compiled' <<<"$kernel_lines" \
      && python3 -c 'import sys; t = [float(x) for x in sys.argv[1].split()]; sys.exit(0 if max(t) < float(sys.argv[2]) else 1)' "$loads" "${KERNEL_LOAD_MAX_S:-60}"; then
    ok "compiled kernels loaded from the image's cache at start-up, none compiled: $(echo $loads) s"
  else
    bad "compiled kernels loaded from the image's cache at start-up, none compiled, in < ${KERNEL_LOAD_MAX_S:-60} s (got: '${kernel_lines}')"
    "$ENGINE" logs --tail 20 "$container" 2>&1 | sed 's/^/  | /'
  fi

  reply=$(http POST "$base/v1/allocate" '{"torque": [1.0, 2.0]}')
  if [ "${reply%% *}" = 422 ]; then
    ok "POST /v1/allocate with a 2-component torque -> 422"
  else
    bad "POST /v1/allocate with a 2-component torque -> 422 (got: ${reply:0:300})"
  fi

  # The server process must be PID 1 (exec form, so it gets SIGTERM itself) and not root.
  pid1=$("$ENGINE" exec "$container" python -c '
import os
status = dict(l.split(":", 1) for l in open("/proc/1/status"))
cmd = open("/proc/1/cmdline").read().replace("\0", " ")
print(status["Uid"].split()[0], cmd)' 2>&1)
  uid=${pid1%% *}
  if [ -n "$uid" ] && [ "$uid" != 0 ] && [ "$uid" -eq "$uid" ] 2>/dev/null; then
    ok "PID 1 runs as non-root (uid $uid)"
  else
    bad "PID 1 runs as non-root (got: $pid1)"
  fi
  case "$pid1" in
    *uvicorn*) ok "PID 1 is uvicorn: ${pid1#* }" ;;
    *) bad "PID 1 is uvicorn (got: $pid1)" ;;
  esac
fi

# --- graceful stop -----------------------------------------------------------------------------
if [ "$("$ENGINE" inspect --format '{{.State.Running}}' "$container" 2>/dev/null)" = true ]; then
  t0=$(date +%s.%N)
  "$ENGINE" kill --signal TERM "$container" >/dev/null
  code=$(timeout $((STOP_LIMIT_S + 5)) "$ENGINE" wait "$container" 2>/dev/null | tail -1)
  elapsed=$(python3 -c "import sys; print(f'{float(sys.argv[2]) - float(sys.argv[1]):.1f}')" "$t0" "$(date +%s.%N)")
  if [ "$code" = 0 ] && python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) <= $STOP_LIMIT_S else 1)" "$elapsed"; then
    ok "SIGTERM -> exit status 0 after $elapsed s (limit $STOP_LIMIT_S s)"
  else
    bad "SIGTERM -> exit status 0 within $STOP_LIMIT_S s (status '${code:-none}' after $elapsed s)"
    "$ENGINE" logs --tail 20 "$container" 2>&1 | sed 's/^/  | /'
  fi
else
  bad "container still running before the SIGTERM test"
  "$ENGINE" logs --tail 40 "$container" 2>&1 | sed 's/^/  | /'
fi

# --- hardened: read-only root filesystem, an arbitrary uid, no capabilities ---------------------
# What a platform team runs (Kubernetes readOnlyRootFilesystem + runAsUser, OpenShift's arbitrary
# uids, docker/compose.yaml's hardening): the kernels must load from the image's build-time cache
# through a copy in the tmpfs, not compile and not fail.
hard_uid=43210
hardening=(--read-only --tmpfs /tmp --user "$hard_uid:0" --cap-drop ALL --security-opt no-new-privileges)
"$ENGINE" rm -f "$container" >/dev/null 2>&1 || true
log "run $IMAGE hardened (${hardening[*]}) on $base"
if "$ENGINE" run -d --name "$container" -p "127.0.0.1:$port:8000" "${hardening[@]}" "$IMAGE" >/dev/null 2>"$errfile"; then
  ready=0
  for _ in $(seq 1 "$READY_S"); do
    reply=$(http GET "$base/healthz")
    case "$reply" in 200\ *) ready=1; break ;; esac
    [ "$("$ENGINE" inspect --format '{{.State.Running}}' "$container" 2>/dev/null)" = true ] || break
    sleep 1
  done
  if [ "$ready" = 1 ]; then
    ok "hardened (read-only, uid $hard_uid:0, no capabilities): GET /healthz -> 200"
  else
    bad "hardened (read-only, uid $hard_uid:0, no capabilities): GET /healthz -> 200 within ${READY_S} s (last: $reply)"
    "$ENGINE" logs --tail 40 "$container" 2>&1 | sed 's/^/  | /'
  fi
  # Each worker says where its kernels came from: the build-time cache copied to the tmpfs, none compiled.
  lines=$("$ENGINE" logs "$container" 2>&1 | grep 'compiled kernels ready in')
  if [ -n "$lines" ] && ! grep -qv ' 0 compiled; build-time cache copied to /tmp/' <<<"$lines"; then
    ok "hardened: kernels loaded from the build-time cache copied to /tmp, none compiled"
  else
    bad "hardened: kernels loaded from the build-time cache copied to /tmp, none compiled (got: '${lines}')"
  fi
  sed 's/^.*compiled kernels ready/  | compiled kernels ready/' <<<"$lines"
  if [ "$ready" = 1 ]; then
    # A batch over HTTP equals the library's own answer, computed in the same hardened container.
    body='{"torques": [[1.0, 0.0, 0.0], [0.0, 0.0, 10.0], [0.0, 2.0, -3.0], [0.0, 0.0, 100.0]],
           "gazes_deg": [[0.0, 0.0], [15.0, -5.0], [-20.0, 10.0], [0.0, 0.0]]}'
    reply=$(http POST "$base/v1/allocate/batch" "$body")
    expected=$("$ENGINE" exec "$container" python -c '
import json, sys
import allocator
b = json.loads(sys.argv[1])
r = allocator.allocate_batch(b["torques"], gazes=b["gazes_deg"])
print(json.dumps({"tensions": r.tensions.tolist(), "forces": r.forces.tolist(), "status": list(r.status)}))' "$body" 2>&1)
    if [ "${reply%% *}" = 200 ] && python3 -c '
import json, math, sys
got, want = json.loads(sys.argv[1]), json.loads(sys.argv[2])
assert got["status"] == want["status"], (got["status"], want["status"])
for key in ("tensions", "forces"):
    for g, w in zip(got[key], want[key], strict=True):
        for a, b in zip(g, w, strict=True):
            assert math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12), (key, g, w)
' "${reply#* }" "$expected"; then
      ok "hardened: POST /v1/allocate/batch (4 rows, one unattainable) equals allocator.allocate_batch"
    else
      bad "hardened: POST /v1/allocate/batch equals allocator.allocate_batch (got: ${reply:0:300}; library: ${expected:0:300})"
    fi
  fi
  "$ENGINE" rm -f "$container" >/dev/null 2>&1 || true
else
  sed 's/^/  | /' "$errfile"
  bad "hardened container starts"
fi

# `eye-alloc compare` as the same arbitrary uid, read-only, writing into a mounted volume.
outdir=$(mktemp -d)
chmod 0777 "$outdir"
if "$ENGINE" run --rm "${hardening[@]}" -v "$outdir:/out:Z" "$IMAGE" \
    eye-alloc compare --suite primitives --out /out/primitives -q >"$errfile" 2>&1 \
  && [ -s "$outdir/primitives/results.csv" ] && [ -s "$outdir/primitives/manifest.json" ]; then
  ok "hardened: eye-alloc compare writes results.csv and manifest.json into a mounted volume"
else
  bad "hardened: eye-alloc compare writes into a mounted volume"
  tail -20 "$errfile" | sed 's/^/  | /'
fi
rm -rf "$outdir" 2>/dev/null || "$ENGINE" unshare rm -rf "$outdir" 2>/dev/null || true

log "image size: $((size / 1000000)) MB"
summary
[ "$failed" = 0 ]
