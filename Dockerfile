# etc-consensus dashboard: gunicorn serving app.wsgi:server on 0.0.0.0:8050.
#
#   docker build -t etc-consensus .                      # the runtime image (last stage)
#   docker run --rm -p 127.0.0.1:8050:8050 etc-consensus
#   # more workers: -e WEB_CONCURRENCY=8; any gunicorn flag: -e GUNICORN_CMD_ARGS="--threads 2"
#   docker build --target test -t etc-consensus-test .   # plus the test tools and the checkout
#   docker run --rm etc-consensus-test                   # runs tests/test_deployment.py
#
# Every install goes through .ci/install, the script CI runs (.ci/run), at the versions of
# constraints.txt (the lock, written by .ci/lock); tests/test_deployment.py checks this file
# against both. Layers: the dependencies first (they change with pyproject.toml or the
# lock only), then the source, so a source edit rebuilds only the wheel and its install.
FROM python:3.11-slim AS deps

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    BROWSER_PATH=/usr/bin/chromium

WORKDIR /app
COPY .ci/install .ci/install
COPY pyproject.toml constraints.txt ./
# As root, before switching user: Chromium and the runtime dependencies, pinned.
RUN bash .ci/install runtime && rm -rf /var/lib/apt/lists/*

# A non-root user owns nothing in /app (read-only), only its home. At run time the export
# browser's profile and the sweep's job cache go to /tmp; home gets Chromium's crash
# reports, fontconfig's cache and numba's cache (the per-agent kernels, compiled once).
RUN useradd --create-home --uid 10001 --shell /usr/sbin/nologin etc

# ---- the wheel, built from the source (the product: tests/test_wheel.py builds the same)
FROM deps AS wheel
COPY . /src
RUN bash /src/.ci/install wheel /wheels

# ---- docker build --target test: the runtime's dependencies plus the test tools, the checkout
FROM deps AS test
COPY . /app
RUN bash .ci/install test && rm -rf /var/lib/apt/lists/*
USER etc
CMD ["python", "-m", "pytest", "-p", "no:cacheprovider", "tests/test_deployment.py"]

# ---- the runtime image (the default target): the wheel installed, no source, no test tools
FROM deps AS runtime
COPY --from=wheel /wheels /wheels
RUN bash .ci/install package /wheels && rm -rf /wheels
# gunicorn's settings, each one overridable from the environment (see the file)
COPY gunicorn.conf.py /app/gunicorn.conf.py
USER etc
# numba's cache filled at build time, in the user's home (the installed package is
# read-only): the compiled event loop and the per-agent kernels, so that the first start
# spends no 17-35 s compiling (a host whose CPU differs from the build machine's compiles
# once more, in the background; the numpy loop answers meanwhile)
RUN etc-consensus simulate --graph example1 --rule thm5 --summary >/dev/null \
 && etc-consensus simulate --graph ring:12 --rule seyboth --summary >/dev/null

EXPOSE 8050
HEALTHCHECK --interval=30s --timeout=5s --start-period=30s --retries=3 \
    CMD ["python", "-c", "import sys, urllib.request; r = urllib.request.urlopen('http://127.0.0.1:8050/health', timeout=4); sys.exit(0 if r.status == 200 else 1)"]

# docker stop sends SIGTERM: the workers have graceful_timeout (3 s) to finish, end their
# export browser and job processes, and the master exits (1.0-1.5 s measured outside Docker,
# idle and after a PDF export: docs/RELIABILITY.md, Deployment).
CMD ["gunicorn", "--config", "/app/gunicorn.conf.py", "app.wsgi:server"]
