"""Configuration: one pydantic-settings class, read from FLIPFLOW_* environment variables."""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Optional

from pydantic import Field, field_validator
from pydantic_settings import BaseSettings, SettingsConfigDict


ROOT_PATH_PATTERN = r"(/[A-Za-z0-9._~-]+)*"
LOOPBACK = ("127.0.0.1", "::1", "localhost")


def default_data_dir() -> Path:
    """Per-user data directory ($XDG_DATA_HOME/flipflow or ~/.local/share/flipflow)."""
    base = os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share"
    return Path(base) / "flipflow"


class Settings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="FLIPFLOW_")

    host: str = "127.0.0.1"
    port: int = Field(8000, ge=1, le=65535)
    data_dir: Path = Field(default_factory=default_data_dir)
    root_path: str = ""  # the path prefix a proxy serves flipflow under and strips ("/flipflow"); "": none
    viewer_enabled: bool = True
    # the 3D viewer's (viser's) own server: loopback only; browsers reach it through the main port (/viewer/)
    viewer_host: str = "127.0.0.1"
    viewer_port: int = Field(0, ge=0, le=65535)  # 0: any free port
    max_body_bytes: int = Field(256 * 1024, ge=1024)
    heavy_concurrency: int = Field(4, ge=1, le=64)  # concurrent sweeps/studies/time responses
    request_timeout_s: float = Field(120.0, gt=0)
    chromium_path: Path = Path("/usr/bin/chromium")  # renders `flipflow paper --figures` PNGs (kaleido)

    # --- exposure, limits and timeouts (README "Operating flipflow" lists each) ---
    allowed_hosts: str = ""  # comma-separated Host names beside localhost, 127.0.0.1, ::1; empty: the bind host
    api_token: Optional[str] = Field(None, min_length=16)  # set: every POST needs Authorization: Bearer <token>
    read_only: bool = False  # refuse every route that starts or stores a job with 403 (previews stay)
    header_timeout_s: float = Field(10.0, gt=0, le=300)  # a request head must arrive within this
    body_timeout_s: float = Field(10.0, gt=0, le=300)  # each piece of a request body
    body_total_timeout_s: float = Field(30.0, gt=0, le=600)  # the whole request body
    send_timeout_s: float = Field(10.0, gt=0, le=300)  # a client that reads nothing for this long is dropped
    keep_alive_s: int = Field(5, ge=1, le=300)  # idle keep-alive connections are closed after this
    max_connections: int = Field(256, ge=8, le=65536)  # open HTTP connections; more are answered 503 and closed
    # open HTTP connections of one client address (a trusted proxy's are not counted); beyond it only /healthz
    max_connections_per_client: int = Field(64, ge=1, le=65536)
    # addresses of reverse proxies whose X-Forwarded-For / -Proto are believed (comma-separated IPs or
    # networks, "*": any); empty: none, every client is the address it connects from
    forwarded_allow_ips: str = ""
    log_interval_s: float = Field(10.0, gt=0, le=3600)  # refusals and timeouts are logged once per interval
    cpu_concurrency: int = Field(2, ge=1, le=64)  # CPU-bound requests computing at once (solve, window, ...)
    cpu_queue: int = Field(16, ge=0, le=4096)  # CPU-bound requests waiting; more answer 503
    cpu_wait_s: float = Field(10.0, gt=0, le=600)  # a waiting CPU-bound request answers 503 after this
    max_view_bytes: int = Field(32768, ge=256, le=16 * 1024 * 1024)  # a stored view state, as JSON
    store_max_rows: int = Field(100_000, ge=1)  # stored scenarios and studies together
    store_max_bytes: int = Field(256 * 1024 * 1024, ge=4096)  # their JSON bodies together
    viewer_max_message_bytes: int = Field(1024 * 1024, ge=4096, le=64 * 1024 * 1024)  # one websocket message
    viewer_max_sessions: int = Field(32, ge=1, le=4096)  # open viewer websockets
    viewer_sessions_per_client: int = Field(8, ge=1, le=4096)  # of those, one client's (address or forwarded)
    viewer_scene_burst: int = Field(20, ge=1, le=10_000)  # scene posts per client in a burst ...
    viewer_scene_per_s: float = Field(2.0, gt=0, le=1000)  # ... refilled at this rate
    viewer_tokens_per_client: int = Field(64, ge=1, le=512)  # remembered page scenes per client

    @field_validator("root_path")
    @classmethod
    def _root_path(cls, value: str) -> str:
        """The prefix without a trailing slash: /flipflow, flipflow/ and /flipflow/ give /flipflow; / gives none."""
        path = "/" + value.strip().strip("/") if value.strip().strip("/") else ""
        if not re.fullmatch(ROOT_PATH_PATTERN, path):
            raise ValueError("must be a URL path such as /flipflow (letters, digits, - . _ ~ and /)")
        return path

    @field_validator("viewer_host")
    @classmethod
    def _loopback_viewer(cls, value: str) -> str:
        if value.strip().lower().strip("[]") not in LOOPBACK:
            raise ValueError("the 3D viewer's own server binds to loopback only (127.0.0.1, ::1 or localhost); "
                             "browsers reach it through the main port under /viewer/")
        return value.strip().strip("[]")

    @property
    def host_names(self) -> list[str]:
        """The Host names the servers answer: the loopback names always (a health check or a proxy on the
        machine itself; DNS rebinding needs a foreign name), then FLIPFLOW_ALLOWED_HOSTS, else the bind host."""
        names = list(LOOPBACK)
        if self.allowed_hosts.strip():
            extra = [h.strip().lower().strip("[]") for h in self.allowed_hosts.split(",") if h.strip()]
        else:
            extra = [] if self.host in ("", "0.0.0.0", "::") else [self.host.lower().strip("[]")]
        return names + [h for h in extra if h not in names]

    @property
    def database_path(self) -> Path:
        return self.data_dir / "scenarios.sqlite3"
