"""The flipflow command in the test process: `main(argv)` with its output captured, answered like a
finished process (returncode, stdout, stderr), so a CLI test does not pay a fresh interpreter's start
(numba, the web stack). `flipflow_process` runs the real command, for the few smoke tests that need it."""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys

from flipflow.app.cli.commands import main

from tests.support.servers import REPO


def flipflow(*args: str) -> subprocess.CompletedProcess:
    """`flipflow ARGS` run in-process from the checkout's folder (as the command would be)."""
    out, err = io.StringIO(), io.StringIO()
    here = os.getcwd()
    try:
        os.chdir(REPO)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(list(args))
            except SystemExit as exc:  # argparse's usage errors and --help
                code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    finally:
        os.chdir(here)
    return subprocess.CompletedProcess(["flipflow", *args], code, out.getvalue(), err.getvalue())


def flipflow_process(*args: str) -> subprocess.CompletedProcess:
    """`python -m flipflow.app.cli.commands ARGS` in a fresh interpreter."""
    return subprocess.run([sys.executable, "-m", "flipflow.app.cli.commands", *args], cwd=REPO, capture_output=True, text=True,
                          timeout=300)
