# Compose file for the eye-muscle-allocator image (Docker Compose v2, or podman-compose).
#
#   docker compose -f docker/compose.yaml up -d --build           # the HTTP service on 127.0.0.1:8000
#   docker compose -f docker/compose.yaml --profile dask up -d    # + a Dask scheduler and 2 workers
#   docker compose -f docker/compose.yaml --profile dask run --rm compare \
#       --suite random --strategies nonnegative_qp pseudo_inverse --out /out/random
#   docker compose -f docker/compose.yaml --profile dask down
#
# Settings come from the shell (or an .env file next to this one): the service's variables below are
# passed through only when set, otherwise the service's defaults apply (docs/container.md, section
# "Environment variables").
name: eye-alloc

x-image: &image
  image: ${IMAGE:-eye-alloc:latest}
  build:
    context: ..
    dockerfile: docker/Dockerfile
    args:
      BASE_IMAGE: ${BASE_IMAGE:-python:3.12-slim}

# Nothing in the image writes outside /tmp, so the root filesystem can be read-only.
x-hardening: &hardening
  read_only: true
  tmpfs:
    - /tmp
  cap_drop:
    - ALL
  security_opt:
    - no-new-privileges:true

services:
  api:
    <<: [*image, *hardening]
    ports:
      - "${BIND_ADDRESS:-127.0.0.1}:${PUBLISH_PORT:-8000}:8000"
    # HOST and PORT are fixed by the image (0.0.0.0:8000); publish elsewhere with PUBLISH_PORT.
    environment:
      - WORKERS
      - BATCH_LIMIT
      - BODY_LIMIT_BYTES
      - DEFAULT_MODEL
      - API_TOKEN
      - CORS_ORIGINS
      - SOLVE_TIMEOUT_S
      - SHUTDOWN_TIMEOUT_S
      - FORWARDED_ALLOW_IPS
    stop_grace_period: 10s
    restart: unless-stopped

  # --- profile "dask": a cluster for `eye-alloc compare --dask tcp://dask-scheduler:8786` ---------
  # Scheduler, workers and the compare client run the same image, so every process has the same
  # allocator, NumPy and Dask versions (Dask requires matching versions across a cluster).
  dask-scheduler:
    <<: [*image, *hardening]
    profiles: [dask]
    command: ["dask", "scheduler", "--host", "0.0.0.0", "--port", "8786", "--no-dashboard"]
    healthcheck:
      test: ["CMD", "python", "-c", "import socket; socket.create_connection(('127.0.0.1', 8786), 3).close()"]
      interval: 10s
      timeout: 5s
      retries: 5
      start_period: 20s
    restart: unless-stopped

  dask-worker:
    <<: [*image, *hardening]
    profiles: [dask]
    # One thread per worker process: the solvers hold the GIL for most of a partition.
    command:
      - dask
      - worker
      - tcp://dask-scheduler:8786
      - --nthreads
      - "1"
      - --nworkers
      - "${DASK_PROCESSES:-1}"
      - --local-directory
      - /tmp
      - --no-dashboard
    deploy:
      replicas: ${DASK_WORKERS:-2}
    depends_on:
      dask-scheduler:
        condition: service_healthy
    healthcheck:
      disable: true
    restart: unless-stopped

  # A one-off client: `--profile dask run --rm compare ARGS...` appends ARGS to the entrypoint.
  # Results land in $COMPARE_OUT (default docker/out) on the host; set COMPARE_USER="$(id -u):$(id -g)"
  # so the files belong to you (the directory must exist and be writable by that user).
  compare:
    <<: [*image, *hardening]
    profiles: [compare]
    entrypoint: ["eye-alloc", "compare", "--dask", "tcp://dask-scheduler:8786"]
    command: ["--suite", "primitives", "--out", "/out/primitives"]
    user: "${COMPARE_USER:-10001:10001}"
    volumes:
      - "${COMPARE_OUT:-./out}:/out"
    depends_on:
      dask-scheduler:
        condition: service_healthy
      dask-worker:
        condition: service_started
    healthcheck:
      disable: true
    restart: "no"
