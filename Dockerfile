# flipflow: the dashboard, API and 3D viewer in one container.
# Same steps as the README's Quick start: a venv, an editable install, `flipflow serve`.
FROM python:3.11-slim
WORKDIR /opt/flipflow
COPY . .
RUN python3 -m venv .venv && .venv/bin/pip install -q -e .
ENV FLIPFLOW_DATA_DIR=/data \
    FLIPFLOW_VIEWER_HOST=0.0.0.0 \
    NUMBA_CACHE_DIR=/tmp/numba-cache
VOLUME /data
EXPOSE 8000 8080
CMD [".venv/bin/flipflow", "serve", "--host", "0.0.0.0"]
