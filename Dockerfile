# flipflow: the dashboard, API, docs and 3D viewer in one container, on one port (8000).
# Same steps as the README's Quick start: a venv, an editable install, `flipflow serve`.
# The 3D viewer's own (viser) server listens on a free loopback port inside the container; browsers
# reach its page and websocket through port 8000 (/viewer/...). Behind a proxy that serves flipflow
# under a path prefix and strips it, set FLIPFLOW_ROOT_PATH (e.g. -e FLIPFLOW_ROOT_PATH=/flipflow).
FROM python:3.11-slim
WORKDIR /opt/flipflow
COPY . .
RUN python3 -m venv .venv && .venv/bin/pip install -q -e .
ENV FLIPFLOW_DATA_DIR=/data \
    NUMBA_CACHE_DIR=/tmp/numba-cache
VOLUME /data
EXPOSE 8000
CMD [".venv/bin/flipflow", "serve", "--host", "0.0.0.0"]
