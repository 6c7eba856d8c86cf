# One image for every axlewatch role; the command chooses: serve | dashboard | worker | process.
# Build:  docker build -t axlewatch .
# Stage 1 builds wheels from the pinned requirements; stage 2 installs them, no compiler.
FROM python:3.11-slim-bookworm AS build
ENV PIP_NO_CACHE_DIR=1 PIP_DISABLE_PIP_VERSION_CHECK=1
WORKDIR /src
COPY requirements.lock ./
RUN pip wheel --wheel-dir /wheels -r requirements.lock
COPY pyproject.toml README.md ./
COPY axlewatch ./axlewatch
COPY backend ./backend
COPY dashboard ./dashboard
COPY simulator ./simulator
RUN pip wheel --no-deps --wheel-dir /wheels .

FROM python:3.11-slim-bookworm AS runtime
ENV PYTHONDONTWRITEBYTECODE=1 PYTHONUNBUFFERED=1 PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    AXLEWATCH_DATA_DIR=/var/lib/axlewatch NUMBA_CACHE_DIR=/var/lib/axlewatch/numba-cache
COPY --from=build /wheels /wheels
RUN pip install --no-index --find-links /wheels /wheels/*.whl && rm -rf /wheels \
    && useradd --system --uid 10001 --home-dir /var/lib/axlewatch --create-home axlewatch
USER axlewatch
WORKDIR /var/lib/axlewatch
EXPOSE 8000 8050
HEALTHCHECK --interval=15s --timeout=3s --start-period=30s --retries=3 \
    CMD python -c "import os, urllib.request; urllib.request.urlopen('http://127.0.0.1:' + os.environ.get('AXLEWATCH_HEALTH_PORT', '8000') + os.environ.get('AXLEWATCH_HEALTH_PATH', '/healthz'), timeout=2)"
ENTRYPOINT ["axlewatch"]
CMD ["serve", "--host", "0.0.0.0"]
