"""A real TLS-terminating reverse proxy for tests: Debian's nginx with the README's `location` block.

The nginx configuration of the README's deployment guide (the ```nginx block) is the one tested: its
`map` and `location /flipflow/ { ... }` blocks are taken from the README verbatim, only the upstream
port is replaced by the test server's, and they are wrapped in a server block that listens on a free
loopback port with a self-signed certificate made by openssl. nginx runs in the foreground as one
process (`master_process off`) of the user running the tests, with its pid, logs and temp paths
inside the test's directory (large responses such as plotly.min.js are buffered there).
"""

from __future__ import annotations

import re
import shutil
import socket
import ssl
import subprocess
import time
from pathlib import Path

from tests.support.servers import REPO, free_port

NGINX_CANDIDATES = ("nginx", "/usr/sbin/nginx")
PREFIX = "/flipflow/"


def nginx_path() -> str | None:
    for candidate in NGINX_CANDIDATES:
        found = shutil.which(candidate)
        if found:
            return found
    return None


def readme_nginx_blocks(upstream_port: int) -> tuple[str, str]:
    """The `map` block and the `location /flipflow/` block of the README's nginx config, the latter
    aimed at the test server."""
    readme = (REPO / "README.md").read_text(encoding="utf-8")
    config = re.search(r"```nginx\n(.*?)```", readme, re.S).group(1)
    map_block = re.search(r"^map .*?^}", config, re.S | re.M).group(0)
    location = re.search(r"^( *)location /flipflow/ \{.*?^\1\}", config, re.S | re.M).group(0)
    return map_block, location.replace("127.0.0.1:8000", f"127.0.0.1:{upstream_port}")


def self_signed_certificate(directory: Path) -> tuple[Path, Path]:
    cert, key = directory / "cert.pem", directory / "key.pem"
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "2",
                    "-subj", "/CN=127.0.0.1", "-addext", "subjectAltName=IP:127.0.0.1",
                    "-keyout", str(key), "-out", str(cert)], check=True, capture_output=True)
    return cert, key


def nginx_config(directory: Path, port: int, upstream_port: int, cert: Path, key: Path) -> str:
    paths = {name: directory / name for name in ("client_body", "proxy", "fastcgi", "uwsgi", "scgi")}
    for p in paths.values():
        p.mkdir(exist_ok=True)
    map_block, location = readme_nginx_blocks(upstream_port)
    return f"""daemon off;
master_process off;
worker_processes 1;
pid {directory}/nginx.pid;
error_log {directory}/error.log info;
events {{ worker_connections 256; }}
http {{
    access_log {directory}/access.log;
    client_body_temp_path {paths['client_body']};
    proxy_temp_path {paths['proxy']};
    fastcgi_temp_path {paths['fastcgi']};
    uwsgi_temp_path {paths['uwsgi']};
    scgi_temp_path {paths['scgi']};
    include /etc/nginx/mime.types;
{map_block}
    server {{
        listen 127.0.0.1:{port} ssl;
        server_name 127.0.0.1;
        ssl_certificate {cert};
        ssl_certificate_key {key};
{location}
    }}
}}
"""


class ReverseProxy:
    """nginx on https://127.0.0.1:PORT/flipflow/ in front of a flipflow server on `upstream_port`."""

    def __init__(self, directory: Path, upstream_port: int):
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.upstream_port = upstream_port
        self.port = free_port()
        self.base = f"https://127.0.0.1:{self.port}{PREFIX}"
        self.proc: subprocess.Popen | None = None

    def start(self, timeout_s: float = 30.0) -> "ReverseProxy":
        cert, key = self_signed_certificate(self.directory)
        conf = self.directory / "nginx.conf"
        conf.write_text(nginx_config(self.directory, self.port, self.upstream_port, cert, key))
        log = open(self.directory / "nginx.out", "ab")
        self.proc = subprocess.Popen([nginx_path(), "-p", str(self.directory), "-c", str(conf)],
                                     stdout=log, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"nginx exited: {self.log()}")
            if self._accepts():
                return self
            time.sleep(0.05)
        self.stop()
        raise RuntimeError(f"nginx did not listen: {self.log()}")

    def _accepts(self) -> bool:
        try:
            with socket.create_connection(("127.0.0.1", self.port), timeout=1) as raw:
                context = ssl.create_default_context()
                context.check_hostname, context.verify_mode = False, ssl.CERT_NONE
                with context.wrap_socket(raw, server_hostname="127.0.0.1"):
                    return True
        except OSError:
            return False

    def log(self) -> str:
        parts = [self.directory / name for name in ("nginx.out", "error.log")]
        return "\n".join(p.read_text(errors="replace")[-3000:] for p in parts if p.exists())

    def stop(self) -> None:
        if self.proc and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
