"""Runs the `flipflow` command when this package is run with `python -m` (as before it was a package)."""

from .commands import entry

entry()
