"""Shared fixtures: the real flipflow server on a free loopback port; browser availability."""

from __future__ import annotations

import os
import shutil
import sys
import warnings
from pathlib import Path
from typing import Callable, Iterator

import pytest

from tests.support.proxy import nginx_path
from tests.support.servers import RunningServer

try:
    from playwright.sync_api import sync_playwright
    PLAYWRIGHT_MISSING = ""
except ImportError as exc:  # browser tests then skip, or fail the run under FLIPFLOW_REQUIRE_BROWSER
    sync_playwright = None
    PLAYWRIGHT_MISSING = f"Playwright cannot be imported ({exc}; pip install -e '.[test]')"

CHROMIUM = "/usr/bin/chromium"

collect_ignore = ["bench"]  # tests/bench: benchmark scripts, run by hand (README), never collected


@pytest.fixture(scope="session")
def live_server_factory(tmp_path_factory) -> Iterator[Callable[..., str]]:
    """live_server_factory(env=None) -> base URL of a running server; one server per distinct env, shared."""
    servers: dict[tuple, RunningServer] = {}

    def start(env: dict[str, str] | None = None) -> str:
        key = tuple(sorted((env or {}).items()))
        old = servers.get(key)
        if old is not None and not old.healthy():
            # a shared server that died or stopped answering is reported (with its log) and replaced, so
            # one crash shows up as a warning here instead of failing every later test with a refused connection
            warnings.warn(f"the shared test server stopped answering (exit code {old.proc.poll()}); "
                          f"its log ends:\n{old.log()[-2000:]}")
            old.stop(kill=True)
            old = None
        if old is None:
            servers[key] = RunningServer(tmp_path_factory.mktemp("flipflow-server"), dict(env or {})).start()
        return servers[key].base

    yield start
    for server in servers.values():
        server.stop()


# --disable-background-networking & co.: this machine's closed network refuses Chromium's own calls;
# SwiftShader: the 3D viewer's WebGL canvas renders without a GPU
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--use-gl=swiftshader", "--enable-unsafe-swiftshader",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--no-first-run", "--disable-quic"]


@pytest.fixture(scope="module")
def browser():
    """Debian's chromium driven by Playwright (never a downloaded browser), one per test module."""
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
        yield b
        b.close()


@pytest.fixture()
def live_server(live_server_factory) -> str:
    """Base URL (http://127.0.0.1:PORT) of the real server with the 3D viewer disabled."""
    return live_server_factory()


def proxy_missing() -> list[str]:
    """What the reverse-proxy tests lack on this machine: Debian's nginx, openssl."""
    return ([] if nginx_path() else ["nginx not installed (apt-get install nginx)"]) + \
        ([] if shutil.which("openssl") else ["openssl not installed (apt-get install openssl)"])


def browser_missing() -> list[str]:
    """What the browser tests lack on this machine: Debian's chromium, Playwright."""
    missing = [] if Path(CHROMIUM).exists() else [f"{CHROMIUM} not installed (apt-get install chromium)"]
    return missing + ([PLAYWRIGHT_MISSING] if PLAYWRIGHT_MISSING else [])


def node_missing() -> list[str]:
    """What the dashboard's JavaScript unit tests lack on this machine: Debian's nodejs."""
    return [] if shutil.which("node") else ["node not installed (apt-get install nodejs)"]


def pytest_collection_modifyitems(config, items):
    """Browser tests need Debian's chromium and Playwright, proxy tests nginx and openssl, the JavaScript
    unit tests node; without them they skip, unless FLIPFLOW_REQUIRE_BROWSER is set (CI): then the run fails."""
    for marker, missing in (("browser", browser_missing()), ("proxy", proxy_missing()), ("node", node_missing())):
        if not missing:
            continue
        if os.environ.get("FLIPFLOW_REQUIRE_BROWSER"):
            raise pytest.UsageError(f"{'; '.join(missing)} but FLIPFLOW_REQUIRE_BROWSER is set")
        skip = pytest.mark.skip(reason="; ".join(missing))
        for item in items:
            if marker in item.keywords:
                item.add_marker(skip)


def pytest_sessionfinish(session, exitstatus):
    """The checkout is on sys.path while the tests run, so a stray top-level `core` or `app` import (which a
    user's install cannot satisfy) would pass unnoticed: it fails the run instead."""
    stray = sorted(m for m in sys.modules if m.split(".")[0] in ("core", "app"))
    if stray:
        session.config.get_terminal_writer().line(f"top-level imports of the checkout's folders: {stray[:8]}", red=True)
        session.exitstatus = pytest.ExitCode.TESTS_FAILED
