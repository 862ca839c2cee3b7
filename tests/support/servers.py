"""Start the real flipflow server (uvicorn) on a free loopback port for tests."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
import urllib.request
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

REPO = Path(__file__).resolve().parents[2]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class RunningServer:
    def __init__(self, data_dir: Path, env: dict[str, str] | None = None, port: int | None = None,
                 data_dir_arg: bool = True):
        """`data_dir` holds the log, and is the store (--data-dir) unless `data_dir_arg` is False."""
        self.data_dir = Path(data_dir)
        self.data_dir_arg = data_dir_arg
        self.port = port or free_port()
        self.base = f"http://127.0.0.1:{self.port}"
        self.env = {**os.environ, "FLIPFLOW_VIEWER_ENABLED": "false", **(env or {})}
        self.proc: subprocess.Popen | None = None

    def start(self, timeout_s: float = 60.0) -> "RunningServer":
        self.data_dir.mkdir(parents=True, exist_ok=True)
        self.log_path = self.data_dir / f"server-{self.port}.log"
        self._log = open(self.log_path, "ab")
        store = ["--data-dir", str(self.data_dir)] if self.data_dir_arg else []
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "flipflow.app.cli.commands", "serve", "--host", "127.0.0.1", "--port", str(self.port),
             *store],
            cwd=REPO, env=self.env, stdout=self._log, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"server exited: {self.log()}")
            try:
                with urllib.request.urlopen(self.base + "/healthz", timeout=1) as r:
                    if r.status == 200:
                        return self
            except OSError:
                time.sleep(0.1)
        self.stop()
        raise RuntimeError("server did not become healthy")

    def healthy(self, timeout_s: float = 5.0) -> bool:
        """the process runs and answers GET /healthz within timeout_s"""
        deadline = time.monotonic() + timeout_s
        while self.proc is not None and self.proc.poll() is None:
            try:
                with urllib.request.urlopen(self.base + "/healthz", timeout=2) as r:
                    return r.status == 200
            except OSError:
                if time.monotonic() > deadline:
                    return False
                time.sleep(0.1)
        return False

    def log(self) -> str:
        return self.log_path.read_text(errors="replace")[-5000:]

    def stop(self, kill: bool = False) -> None:
        if self.proc and self.proc.poll() is None:
            (self.proc.kill if kill else self.proc.terminate)()
            try:
                self.proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        if getattr(self, "_log", None):
            self._log.close()


@contextmanager
def running_server(data_dir: Path, env: dict[str, str] | None = None) -> Iterator[RunningServer]:
    server = RunningServer(data_dir, env).start()
    try:
        yield server
    finally:
        server.stop()
