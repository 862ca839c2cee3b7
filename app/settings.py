"""Configuration: one pydantic-settings class, read from FLIPFLOW_* environment variables."""

from __future__ import annotations

import os
from pathlib import Path

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict


def default_data_dir() -> Path:
    """Per-user data directory ($XDG_DATA_HOME/flipflow or ~/.local/share/flipflow)."""
    base = os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share"
    return Path(base) / "flipflow"


class Settings(BaseSettings):
    model_config = SettingsConfigDict(env_prefix="FLIPFLOW_")

    host: str = "127.0.0.1"
    port: int = Field(8000, ge=1, le=65535)
    data_dir: Path = Field(default_factory=default_data_dir)
    viewer_enabled: bool = True
    viewer_host: str = "127.0.0.1"
    viewer_port: int = Field(8080, ge=0, le=65535)  # 0: any free port
    max_body_bytes: int = Field(256 * 1024, ge=1024)
    heavy_concurrency: int = Field(4, ge=1, le=64)  # concurrent sweeps/studies/time responses
    solve_concurrency: int = Field(2, ge=1, le=64)  # operating points computed at once (/api/solve, 3D scenes)
    solve_wait_s: float = Field(5.0, ge=0, le=60)  # how long a solve waits for a free place before 503
    request_timeout_s: float = Field(120.0, gt=0)
    chromium_path: Path = Path("/usr/bin/chromium")  # renders `flipflow paper --figures` PNGs (kaleido)

    @property
    def database_path(self) -> Path:
        return self.data_dir / "scenarios.sqlite3"
