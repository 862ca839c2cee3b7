"""flipflow: the design tool for vibrating flip-flow screens, as a Python package.

This folder is the installed package's top (`import flipflow`); the package maps the
repository's folders beneath it: `flipflow.core` is `core/` (the physics, SI only, no web),
`flipflow.app` is `app/` (service, CLI, figures, 3D viewer) and `flipflow.static` is `static/`
(the dashboard).
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("flipflow")
except PackageNotFoundError:  # run from a checkout that was never installed
    __version__ = "0+unknown"
