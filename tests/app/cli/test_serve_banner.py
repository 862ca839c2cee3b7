"""What a real `flipflow serve` prints on a free port: one address to open (viser's own server is internal
and stays quiet), and where the data lives, with the note that the default directory is shared by every
run of the user."""

from __future__ import annotations

import json
import urllib.request

from tests.support.servers import RunningServer
from tests.support.waiting import wait_until


def served_log(tmp_path, data_dir_arg: bool) -> tuple[RunningServer, str]:
    """Start and stop a server with the 3D viewer (its data directory the default one of a user whose
    XDG_DATA_HOME is under tmp_path, or --data-dir); its console output."""
    env = {"FLIPFLOW_VIEWER_ENABLED": "true", "XDG_DATA_HOME": str(tmp_path / "xdg")}
    server = RunningServer(tmp_path / "run", env, data_dir_arg=data_dir_arg).start(timeout_s=120)
    try:
        def viewer_running():
            with urllib.request.urlopen(server.base + "/api/viewer", timeout=10) as r:
                return json.loads(r.read())["running"]
        wait_until(viewer_running, timeout=120, what="the 3D viewer's start")
    finally:
        server.stop()
    return server, server.log()


def test_the_banner_names_one_address_and_the_shared_default_data_directory(tmp_path):
    server, log = served_log(tmp_path, data_dir_arg=False)
    assert f"dashboard on http://127.0.0.1:{server.port}" in log
    assert f"data in {tmp_path / 'xdg' / 'flipflow'}: the default, shared by every flipflow run of this user" in log
    # the only URLs printed are flipflow's own: viser's panel (its loopback HTTP and websocket URL) is not
    urls = {w.strip("()[],") for w in log.split() if "://" in w}
    assert urls == {f"http://127.0.0.1:{server.port}"}, urls
    assert "Websocket" not in log and "viser" not in log.lower().replace("3d view", "")


def test_a_given_data_directory_is_named_without_the_shared_note(tmp_path):
    server, log = served_log(tmp_path, data_dir_arg=True)
    assert f"data in {tmp_path / 'run'} (--data-dir / FLIPFLOW_DATA_DIR)" in log
    assert "shared by every" not in log
