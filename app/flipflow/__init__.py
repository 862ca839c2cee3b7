"""flipflow: the design tool for vibrating flip-flow screens, as a Python package.

    import flipflow
    s = flipflow.load_preset("paper-calibrated", material_mass_kg=7000)
    r = flipflow.Model(s).solve()
    r.plot_period()

This folder is the installed package's top (`import flipflow`); the package maps the
repository's folders beneath it: `flipflow.core` is `core/` (the physics, SI only, no web),
`flipflow.app` is `app/` (service, CLI, figures, 3D viewer) and `flipflow.static` is `static/`
(the dashboard). The public API below is `flipflow.app.library.model` (app/library/model.py); the figures
it draws are defined once in `flipflow.app.figures.specs` (app/figures/specs.py).
"""

from importlib.metadata import PackageNotFoundError, version

from flipflow.app.library.model import (InvalidInput, ModalAnalysis, Model, Scenario, SolveResult, StudyResult,
                                        SweepResult, Targets, TransientResult, load_preset, presets, schema)
from flipflow.app.library.recording import RecordingResult, read_recording
from flipflow.core.recording import SensorMap
from flipflow.core.recording_example import generate_example as example_recording

try:
    __version__ = version("flipflow")
except PackageNotFoundError:  # run from a checkout that was never installed
    __version__ = "0+unknown"

__all__ = ["InvalidInput", "ModalAnalysis", "Model", "RecordingResult", "Scenario", "SensorMap", "SolveResult",
           "StudyResult", "SweepResult", "Targets", "TransientResult", "example_recording", "load_preset", "presets",
           "read_recording", "schema", "__version__"]
