#!/usr/bin/env bash
# A containerised run: build the image, start the service in it, call it from outside with
# examples/http_client.py, run a CLI comparison in a second container writing to a host directory,
# and stop everything. Docker or Podman (ENGINE=podman).
#
#   examples/container_run.sh                 # from the repository root
#   DRY_RUN=1 examples/container_run.sh       # print the commands, run nothing
#   IMAGE=eye-alloc:dev PORT=8001 examples/container_run.sh
#
# The image is docker/Dockerfile's (docs/container.md): a non-root user, port 8000 inside, the
# HEALTHCHECK on /healthz, the eye-alloc CLI in the same image. Results land in $OUT (runs/container).
set -euo pipefail

ENGINE=${ENGINE:-docker}
IMAGE=${IMAGE:-eye-alloc}
PORT=${PORT:-8000}
OUT=${OUT:-runs/container}
NAME=${NAME:-eye-alloc-example}
BUILD=${BUILD:-1}          # 0: use an image already built

run() {
    echo "+ $*"
    if [ -z "${DRY_RUN:-}" ]; then "$@"; fi
}

cd "$(dirname "$0")/.."
if [ "$BUILD" = 1 ]; then
    run "$ENGINE" build -f docker/Dockerfile -t "$IMAGE" .
fi
run "$ENGINE" run -d --rm --name "$NAME" -p "127.0.0.1:$PORT:8000" --read-only --tmpfs /tmp "$IMAGE"
if [ -z "${DRY_RUN:-}" ]; then
    trap '"$ENGINE" stop "$NAME" >/dev/null 2>&1 || true' EXIT
    for _ in $(seq 1 120); do        # the service answers /healthz once its workers are up
        python3 -c "import urllib.request as u; u.urlopen('http://127.0.0.1:$PORT/healthz', timeout=1)" \
            2>/dev/null && break
        sleep 0.5
    done
fi
run python3 examples/http_client.py "http://127.0.0.1:$PORT"
run mkdir -p "$OUT"
# The CLI from the same image, as the invoking user so the files are yours; /out is the host's $OUT.
run "$ENGINE" run --rm --user "$(id -u):$(id -g)" -v "$PWD/$OUT:/out" "$IMAGE" \
    eye-alloc compare --suite primitives --out /out/primitives -q
run ls "$OUT/primitives"
