# One image for every axlewatch role; the command chooses: serve | dashboard | worker | process.
# Build:  docker build -t axlewatch .      Run:  docker run axlewatch serve --host 0.0.0.0
# Stage 1 installs the pinned requirements and the package into a virtualenv and removes
# what is not needed at run time; stage 2 copies only that virtualenv (no wheels, no pip
# cache, no compiler), runs as a non-root user and compiles the simulator's numba kernels
# into the image's cache once, so a container does not compile them at start.
FROM python:3.11-slim-bookworm AS build
ENV PIP_NO_CACHE_DIR=1 PIP_DISABLE_PIP_VERSION_CHECK=1
RUN python -m venv /opt/axlewatch
ENV PATH=/opt/axlewatch/bin:$PATH
WORKDIR /src
COPY requirements.lock ./
RUN pip install -r requirements.lock
COPY pyproject.toml README.md ./
COPY axlewatch ./axlewatch
COPY backend ./backend
COPY dashboard ./dashboard
COPY simulator ./simulator
# Not needed at run time, so not copied into the image: the dependencies' test suites
# (numba's alone is 13 MB), Dash's source maps and development bundle (served only in debug
# mode) and pip/setuptools. The byte code of what stays is kept: imports do not compile
# at every start (the venv is read-only for the axlewatch user).
RUN pip install --no-deps . && pip check \
    && site=$(python -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])') \
    && find "$site" -mindepth 2 -depth -type d -name tests -exec rm -rf {} + \
    && find "$site/dash" \( -name '*.js.map' -o -name '*.dev.js' \) -delete \
    && pip uninstall --yes --quiet pip setuptools

FROM python:3.11-slim-bookworm AS runtime
# glibc malloc: blocks up to 4 MB from the heap, up to 16 MB of free heap kept; by default,
# depending on what the process allocated before, the automatic-band detector's temporaries
# (0.1-1 MB arrays) are mapped and unmapped on every window: ~680 page faults and ~2 ms of
# system time a window (docs/performance.md, "Issue 16: the speed of the whole detector,
# session 7")
ENV PYTHONUNBUFFERED=1 PYTHONDONTWRITEBYTECODE=1 \
    PATH=/opt/axlewatch/bin:$PATH \
    AXLEWATCH_DATA_DIR=/var/lib/axlewatch NUMBA_CACHE_DIR=/var/lib/axlewatch/numba-cache \
    GLIBC_TUNABLES=glibc.malloc.mmap_threshold=4194304:glibc.malloc.trim_threshold=16777216
RUN useradd --system --uid 10001 --home-dir /var/lib/axlewatch --create-home axlewatch
COPY --from=build /opt/axlewatch /opt/axlewatch
COPY deploy/healthcheck.py /opt/axlewatch/healthcheck.py
USER axlewatch
WORKDIR /var/lib/axlewatch
RUN axlewatch simulate healthy-300kmh-fra6 --duration 0.05 --out /tmp/warm-up.npz \
    && rm -f /tmp/warm-up.npz
EXPOSE 8000 8050
HEALTHCHECK --interval=10s --timeout=15s --start-period=60s --retries=3 \
    CMD ["/opt/axlewatch/bin/python", "/opt/axlewatch/healthcheck.py"]
ENTRYPOINT ["axlewatch"]
CMD ["serve", "--host", "0.0.0.0"]
