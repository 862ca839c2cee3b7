"""The README's Quick start is what CI and the Dockerfile run (they must stay true on a fresh machine)."""

from __future__ import annotations

import os
import re
import subprocess
import sys

import pytest

from tests import conftest
from tests.support.servers import REPO


def quick_start_commands() -> list[str]:
    readme = (REPO / "README.md").read_text()
    assert readme.startswith("## Quick start\n")
    section = readme.split("\n## ", 2)[0]
    return re.findall(r"```sh\n(.+?)\n```", section, flags=re.S)


def test_quick_start_has_two_one_line_commands():
    commands = quick_start_commands()
    assert len(commands) == 2 and all("\n" not in c for c in commands)
    serve, test = commands
    assert serve.endswith("flipflow serve") and test.endswith("-m pytest")


def test_ci_runs_the_readme_test_command_verbatim():
    ci = (REPO / ".ci" / "run").read_text().splitlines()
    assert quick_start_commands()[1] in ci
    assert "export FLIPFLOW_REQUIRE_BROWSER=1" in " ".join(ci)  # browser tests may not skip in CI


def test_dockerfile_installs_like_the_readme():
    serve = quick_start_commands()[0]
    install = serve.removesuffix(" && .venv/bin/flipflow serve")
    assert f"RUN {install}\n" in (REPO / "Dockerfile").read_text()


def benchmark_section_commands() -> list[str]:
    readme = (REPO / "README.md").read_text()
    section = readme.split("\n## Tests and benchmarks\n", 1)[1].split("\n## ", 1)[0]
    block = re.findall(r"```sh\n(.+?)\n```", section, flags=re.S)[0]
    return [line.split("#", 1)[0].strip() for line in block.splitlines()]


def test_readme_benchmark_commands_run_scripts_under_tests_bench():
    scripts = [c.split()[1] for c in benchmark_section_commands() if c.split()[1].endswith(".py")]
    assert len(scripts) >= 5
    for script in scripts:
        assert script.startswith("tests/bench/") and (REPO / script).is_file(), script
    assert not (REPO / "bench").exists(), "benchmarks live under tests/bench"


def test_pytest_does_not_collect_the_benchmarks():
    assert "bench" in conftest.collect_ignore
    assert not any(p.name.startswith("test_") for p in (REPO / "tests" / "bench").glob("*.py"))


def collect_without_playwright(tmp_path, require: bool) -> subprocess.CompletedProcess:
    """pytest --collect-only of this module in a fresh interpreter where `import playwright` fails."""
    fake = tmp_path / "playwright"
    fake.mkdir(exist_ok=True)
    (fake / "__init__.py").write_text('raise ImportError("Playwright removed for this test")\n')
    env = {k: v for k, v in os.environ.items() if k != "FLIPFLOW_REQUIRE_BROWSER"}
    env["PYTHONPATH"] = os.pathsep.join([str(tmp_path), str(REPO)])
    if require:
        env["FLIPFLOW_REQUIRE_BROWSER"] = "1"
    return subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider",
                           "tests/app/cli/test_project_commands.py"], cwd=REPO, env=env, capture_output=True,
                          text=True, timeout=120)


def test_missing_playwright_fails_the_run_when_browsers_are_required(tmp_path):
    required = collect_without_playwright(tmp_path, require=True)
    assert required.returncode == pytest.ExitCode.USAGE_ERROR, required.stdout + required.stderr
    assert "Playwright cannot be imported" in required.stderr and "FLIPFLOW_REQUIRE_BROWSER" in required.stderr
    optional = collect_without_playwright(tmp_path, require=False)
    assert optional.returncode == pytest.ExitCode.OK, optional.stdout + optional.stderr


def pinned_versions() -> dict[str, str]:
    lines = (REPO / "tests" / "constraints.txt").read_text().splitlines()
    pins = [line.split("==") for line in lines if line and not line.startswith("#")]
    assert all(len(p) == 2 for p in pins), "every constraint pins one version (name==version)"
    return {re.sub(r"[-_.]+", "-", name).lower(): version for name, version in pins}


def test_the_test_command_installs_the_pinned_versions_of_every_dependency():
    import tomllib
    assert "pip install -q -c tests/constraints.txt -e \".[test]\"" in quick_start_commands()[1]
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    wanted = project["dependencies"] + [d for extra in project["optional-dependencies"].values() for d in extra]
    names = {re.sub(r"[-_.]+", "-", re.split(r"[\[<>=!~; ]", d, maxsplit=1)[0]).lower() for d in wanted}
    pins = pinned_versions()
    missing = sorted(names - set(pins))
    assert not missing, f"tests/constraints.txt pins no version of {missing}"
