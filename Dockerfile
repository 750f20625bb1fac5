# etc-consensus dashboard: gunicorn serving app.wsgi:server on 0.0.0.0:8050.
#
# The install is CI's own: .ci/install (Debian's chromium + chromium-driver,
# then `pip install -e '.[test]'`) is the script .ci/run uses, so the image and
# CI cannot drift apart (tests/test_deployment.py checks this file against it).
#
#   docker build -t etc-consensus .
#   docker run --rm -p 127.0.0.1:8050:8050 etc-consensus
#   # more workers:  -e GUNICORN_CMD_ARGS="--workers 8"
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    BROWSER_PATH=/usr/bin/chromium

WORKDIR /app
COPY . /app

# As root, before switching user: exactly what CI runs.
RUN bash .ci/install && rm -rf /var/lib/apt/lists/*

# A non-root user owns nothing in /app (read-only code), only its home
# (Chromium's profile for the static export).
RUN useradd --create-home --uid 10001 --shell /usr/sbin/nologin etc
USER etc

EXPOSE 8050
HEALTHCHECK --interval=30s --timeout=5s --start-period=30s --retries=3 \
    CMD ["python", "-c", "import sys, urllib.request; r = urllib.request.urlopen('http://127.0.0.1:8050/health', timeout=4); sys.exit(0 if r.status == 200 else 1)"]

CMD ["gunicorn", "--bind", "0.0.0.0:8050", "--workers", "4", "--threads", "4", "--timeout", "30", "--preload", "--log-level", "warning", "app.wsgi:server"]
