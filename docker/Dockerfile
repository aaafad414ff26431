# Image for the eye-muscle-allocator HTTP service (and the `eye-alloc` CLI, e.g. for Dask jobs).
#
#   docker build -f docker/Dockerfile -t eye-alloc .
#   docker run --rm -p 127.0.0.1:8000:8000 eye-alloc
#
# Two stages: `build` makes a venv in /opt/venv with every dependency pinned by requirements.lock
# (used as pip constraints) and the project itself; `runtime` is a fresh copy of the same base with
# that venv copied in, so no compiler, pip cache or build tool reaches the final image.
# Configuration is by environment variables only (see docs/container.md).
ARG BASE_IMAGE=python:3.12-slim

FROM ${BASE_IMAGE} AS build
ENV PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_NO_CACHE_DIR=1 PIP_ROOT_USER_ACTION=ignore
RUN python -m venv /opt/venv
WORKDIR /src
# Dependencies first, in their own layer, so editing the source does not re-download them.
# The list comes from pyproject.toml ([project] dependencies); the versions from requirements.lock.
COPY pyproject.toml requirements.lock ./
RUN python -c "import tomllib; print('\n'.join(tomllib.load(open('pyproject.toml', 'rb'))['project']['dependencies']))" \
      > /tmp/requirements.in \
 && /opt/venv/bin/pip install -q -c requirements.lock -r /tmp/requirements.in
COPY README.md ./
COPY allocator ./allocator
COPY service ./service
# --no-deps: everything needed is already installed at the locked versions; a non-editable install
# puts the packages (with allocator/data/*.json) into site-packages, so /src is not needed later.
# Test suites shipped inside the wheels are dead weight in a service image; bytecode is compiled here
# (pip does it, compileall catches the rest) because the runtime user cannot write into /opt/venv.
# SCS's MKL build (~105 MB) is only loaded on request or by SCS's AUTO choice, which falls back to
# the bundled QDLDL build when it is absent; the allocator never calls SCS (cvxpy runs Clarabel).
RUN /opt/venv/bin/pip install -q --no-deps -c requirements.lock . \
 && find /opt/venv/lib -depth -type d -name tests -path '*/site-packages/*' -exec rm -rf {} + \
 && rm -f /opt/venv/lib/python3*/site-packages/scs/_scs_mkl*.so \
 && /opt/venv/bin/python -m compileall -q -j 0 /opt/venv/lib >/dev/null \
 && /opt/venv/bin/python -c "import allocator, service.app, uvicorn, distributed, scs, pyarrow.parquet"
# The engine's numba kernels, compiled here into the installed package's own __pycache__ (numba's
# index is keyed on each source's content hash, the Python version and the CPU, so it stays valid in
# the runtime stage's copy). At start-up the package is not writable for the runtime user (any uid,
# read-only root filesystem or not), so each process copies these files (about 0.5 MB, milliseconds)
# into a writable private cache directory — ~/.cache or /tmp (a tmpfs) — and loads them from there
# (allocator/_compiled.py, docs/container.md). On a CPU unlike the build machine's numba compiles them
# once into that copy; with nothing writable at all, in memory in each process.
# From / rather than /src: `python -m` puts the working directory first on sys.path, and the kernels
# must be compiled for the installed package, not for the sources beside it.
RUN cd / && /opt/venv/bin/python -m allocator.solvers

FROM ${BASE_IMAGE} AS runtime
ARG UID=10001
# HOST/PORT/WORKERS are read by /app/serve.py, everything else by the service itself.
# WORKERS is unset on purpose: serve.py then uses the CPUs the container may use (capped at 4).
# One BLAS/OpenMP thread per worker: the problems are 6x3, threads only oversubscribe the CPUs.
ENV PATH=/opt/venv/bin:$PATH \
    PYTHONUNBUFFERED=1 \
    PYTHONDONTWRITEBYTECODE=1 \
    HOST=0.0.0.0 \
    PORT=8000 \
    OMP_NUM_THREADS=1 \
    OPENBLAS_NUM_THREADS=1 \
    MKL_NUM_THREADS=1 \
    MPLCONFIGDIR=/tmp/matplotlib
RUN groupadd --gid ${UID} app \
 && useradd --uid ${UID} --gid app --create-home --home-dir /home/app --shell /usr/sbin/nologin app
COPY --from=build /opt/venv /opt/venv
COPY docker/serve.py /app/serve.py
WORKDIR /home/app
# Numeric user so that runAsNonRoot-style checks can verify it without reading /etc/passwd. Any other
# uid works too (OpenShift's arbitrary uids, `--user 43210:0`): nothing needs to be owned by it.
USER ${UID}:${UID}
# The build-time kernel cache loads in this stage, as the runtime user, from a copy (no compile):
# a check that the copy path works before the image is tagged.
RUN python -c "from allocator.solvers import kernel_report as k, warm_up as w; w(); r = k(); print(r); assert ' 0 compiled' in r, r" \
 && rm -rf /home/app/.cache
EXPOSE 8000
# Python rather than curl: the slim base has no curl, and this adds nothing to the image.
HEALTHCHECK --interval=30s --timeout=5s --start-period=20s --retries=3 \
  CMD ["python", "-c", "import os, urllib.request; urllib.request.urlopen('http://127.0.0.1:%s/healthz' % os.environ.get('PORT', '8000'), timeout=4)"]
# docker stop / podman stop send SIGTERM; serve.py execs uvicorn, so uvicorn is PID 1, receives it
# directly and shuts down gracefully (no shell in between that would swallow the signal).
STOPSIGNAL SIGTERM
CMD ["python", "/app/serve.py"]
