"""The package as a user installs it: the wheel and the sdist of this checkout, installed into a fresh venv.

The checkout is copied and built without build isolation (setuptools, wheel and build come from the
`test` extra: no network at test time): the sdist, a wheel from that sdist, and a wheel straight from
the source, which must hold the same files. The sdist's wheel is installed with `pip install --no-deps`
into a new venv whose dependencies come from this interpreter's site-packages through a .pth file of
plain paths (a plain path is added as it is: the .pth files inside it, such as the checkout's editable
install, are not run). In that venv, run from a scratch directory: `import flipflow` resolves inside the
venv, no top-level `core` or `app` is importable or installed, the dashboard and the presets are inside
the package, the README's Python examples run, and `flipflow serve` serves the dashboard and the API.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import httpx
import pytest

from tests.support.servers import REPO, free_port
from tests.app.library.test_library import readme_python
from tests.support.waiting import wait_until

COPY_IGNORED = shutil.ignore_patterns(".git", ".venv*", "__pycache__", "*.egg-info", "build", "dist",
                                      ".pytest_cache", "node_modules")
SERVE_START_S = 120.0  # a fresh install compiles the numba kernels on first use

# Run by the venv's interpreter: where things resolve, then every Python block of the README.
PROBE = """
import importlib.util, json, sys, sysconfig
from pathlib import Path
import flipflow
site = Path(sysconfig.get_paths()["purelib"])
pkg = Path(flipflow.__file__).parent
facts = {
    "site": str(site), "flipflow": str(pkg), "prefix": sys.prefix,
    "core_spec": importlib.util.find_spec("core") is not None, "app_spec": importlib.util.find_spec("app") is not None,
    "top_level": sorted(p.name for p in site.iterdir()),
    "index_html": (pkg / "static" / "index.html").is_file(),
    "presets_json": (pkg / "core" / "data" / "presets.json").is_file(),
    "nested_pth_ran": hasattr(sys, "flipflow_nested_pth_ran"),
    "editable_finders": [m for m in (getattr(f, "__module__", "") for f in sys.meta_path) if "editable" in m.lower()],
    "modules_from_checkout": sorted(m for m, mod in list(sys.modules.items())
                                    if str(getattr(mod, "__file__", None)).startswith(tuple(sys.argv[1].split(",")))),
}
exec(compile(Path(sys.argv[2]).read_text(encoding="utf-8"), "README.md", "exec"), {"__name__": "readme"})
print(json.dumps(facts))
"""


def run(*cmd: str | Path, cwd: Path, env: dict[str, str] | None = None, timeout: float = 300) -> str:
    out = subprocess.run([str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert out.returncode == 0, f"{' '.join(map(str, cmd))} failed:\n{out.stdout[-3000:]}\n{out.stderr[-3000:]}"
    return out.stdout


def dependency_paths() -> list[str]:
    """This interpreter's purelib and the plain directories its .pth files add (a light venv that reuses
    another's packages), never the checkout (an editable install's path) nor the .pth `import` lines."""
    purelib = Path(sysconfig.get_paths()["purelib"])
    paths = [purelib]
    for pth in sorted(purelib.glob("*.pth")):
        for line in pth.read_text(encoding="utf-8").splitlines():
            p = Path(line.strip())
            if line.strip() and not line.startswith(("import ", "import\t", "#")) and p.is_dir():
                paths.append(p)
    return [str(p) for p in paths if p.resolve() != REPO.resolve()]


def wheel_files(wheel: Path) -> set[str]:
    with zipfile.ZipFile(wheel) as z:
        return {n for n in z.namelist() if ".dist-info/" not in n}


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> dict:
    """Build the sdist and both wheels, install the sdist's wheel into a fresh venv; its paths."""
    tmp = tmp_path_factory.mktemp("package")
    src, dist, direct = tmp / "src", tmp / "dist", tmp / "direct"
    shutil.copytree(REPO, src, ignore=COPY_IGNORED)
    run(sys.executable, "-m", "build", "--no-isolation", "--outdir", dist, src, cwd=tmp)  # sdist, wheel from it
    run(sys.executable, "-m", "build", "--no-isolation", "--wheel", "--outdir", direct, src, cwd=tmp)
    sdist, = dist.glob("flipflow-*.tar.gz")
    wheel, = dist.glob("flipflow-*.whl")
    direct_wheel, = direct.glob("flipflow-*.whl")
    venv = tmp / "venv"
    run(sys.executable, "-m", "venv", "--without-pip", venv, cwd=tmp)
    py = venv / "bin" / "python"
    site = Path(run(py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])", cwd=tmp).strip())
    nested = tmp / "nested"  # a directory on the .pth whose own .pth must not run, as the editable install's
    nested.mkdir()
    (nested / "nested.pth").write_text("import sys; sys.flipflow_nested_pth_ran = True\n", encoding="utf-8")
    (site / "zz_test_dependencies.pth").write_text("\n".join([*dependency_paths(), str(nested)]) + "\n",
                                                   encoding="utf-8")
    run(py, "-m", "pip", "install", "-q", "--no-deps", "--no-index", wheel, cwd=tmp)  # pip from the dependencies
    return {"tmp": tmp, "venv": venv, "python": py, "site": site, "sdist": sdist, "wheel": wheel,
            "direct_wheel": direct_wheel}


def test_the_wheel_from_the_sdist_holds_what_the_direct_wheel_holds(installed):
    files = wheel_files(installed["wheel"])
    assert files == wheel_files(installed["direct_wheel"])
    assert {"flipflow/__init__.py", "flipflow/app/library/model.py", "flipflow/app/web/routes/analysis.py",
            "flipflow/core/model.py", "flipflow/core/data/presets.json", "flipflow/static/index.html",
            "flipflow/static/js/figures.js"} <= files
    assert not any(f.startswith(("core/", "app/", "static/", "tests/")) for f in files)


def test_the_installed_package_is_flipflow_alone_and_runs_the_readme(installed):
    script = installed["tmp"] / "readme_examples.py"
    script.write_text(readme_python(), encoding="utf-8")
    sources = ",".join(str(REPO / d) + "/" for d in ("core", "app", "static"))  # the checkout's package folders
    out = run(installed["python"], "-c", PROBE, sources, script, cwd=installed["tmp"])
    facts = json.loads(out.strip().splitlines()[-1])
    site = Path(facts["site"])
    assert site.is_relative_to(installed["venv"]) and Path(facts["flipflow"]) == site / "flipflow"
    assert not facts["core_spec"] and not facts["app_spec"]
    assert "core" not in facts["top_level"] and "app" not in facts["top_level"]
    assert facts["index_html"] and facts["presets_json"]
    assert not facts["nested_pth_ran"]  # so this interpreter's editable install stays out:
    assert facts["editable_finders"] == [] and facts["modules_from_checkout"] == []


def test_flipflow_serve_from_the_venv_serves_the_dashboard_and_the_api(installed):
    port = free_port()
    data = installed["tmp"] / "serve-data"
    env = {**os.environ, "FLIPFLOW_VIEWER_PORT": "0"}  # the 3D viewer on any free port
    log = open(installed["tmp"] / "serve.log", "wb")
    proc = subprocess.Popen([installed["venv"] / "bin" / "flipflow", "serve", "--host", "127.0.0.1", "--port",
                             str(port), "--data-dir", data], cwd=installed["tmp"], env=env, stdout=log,
                            stderr=subprocess.STDOUT)
    base = f"http://127.0.0.1:{port}"
    try:
        wait_until(lambda: healthy(base) or proc.poll() is not None, SERVE_START_S, 0.2, "the server's /healthz")
        assert proc.poll() is None, (installed["tmp"] / "serve.log").read_text(errors="replace")[-3000:]
        page = httpx.get(base + "/", timeout=30)
        assert page.status_code == 200 and "text/html" in page.headers["content-type"]
        assert "<title>flipflow — flip-flow screen dynamics</title>" in page.text
        solve = httpx.post(base + "/api/solve", json={"params": {"material_mass_kg": 7000.0}}, timeout=120)
        assert solve.status_code == 200, solve.text
        assert solve.json()["preset"] == "paper-calibrated" and len(solve.json()["natural_frequencies_hz"]) == 5
        assert data.is_dir()
    finally:
        proc.terminate()
        proc.wait(timeout=30)
        log.close()


def healthy(base: str) -> bool:
    try:
        return httpx.get(base + "/healthz", timeout=2).status_code == 200
    except httpx.HTTPError:
        return False


def test_the_checkout_install_solves_outside_the_checkout(tmp_path):
    """The test venv's own install of this checkout, used from a directory where the checkout's folders are
    not importable as top-level `core`/`app` (a user's notebook): a solve runs, and nothing loads a
    top-level `core` or `app` (numba's on-disk cache of the impact kernel once named the module `core.impact`
    and failed here, while tests run inside the checkout found that name)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    probe = ("import sys; from flipflow.core.model import FlipFlowModel; from flipflow.core.scenario import resolve;"
             " FlipFlowModel(resolve(None, {})).run_solve();"
             " print(sorted(m for m in sys.modules if m.split('.')[0] in ('core', 'app')))")
    assert run(sys.executable, "-c", probe, cwd=tmp_path, env=env).strip() == "[]"
