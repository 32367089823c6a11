"""A built wheel runs anywhere: installed into a fresh virtual environment outside the repository
(no editable install), it runs a shipped MuJoCo scenario by name, a study of two points and the
environment, from a folder that is not the repository's.

The wheel is built offline from the repository (no isolated build environment: the test
environment's setuptools). The fresh environment gets snakectl from the wheel alone; its
third-party dependencies are this environment's, made visible through a ``.pth`` file (so that
the test installs nothing from a package index), and the test checks that every snakectl module
it imports comes from the fresh environment, not from the repository.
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

import pytest

from conftest import RERUN_ENV, ROOT

pytestmark = pytest.mark.full

#: What the copy of the repository that the wheel is built from leaves out.
_NOT_SOURCES = (".git", ".venv*", "runs", "build", "dist", "*.egg-info", "__pycache__", "*_cache", "site")
#: Files a run needs besides the code: they must be in the wheel.
DATA = (
    "snakectl/plants/mujoco/models/scene.xml",
    "snakectl/plants/mujoco/models/snake.xml",
    "snakectl/scenarios/paper_section5.yaml",
    "snakectl/scenarios/paper_section5_mujoco_fast.yaml",
    "snakectl/studies/tf_size.yaml",
    "snakectl/scenarios/README.md",
)


@pytest.fixture(scope="module")
def fresh(tmp_path_factory):
    """(python, snakectl command, environment) of a fresh venv holding the wheel."""
    base = tmp_path_factory.mktemp("wheel")
    # built from a copy of the sources: a build in the repository would leave build/ there, whose
    # stale files (of a module since removed) a later wheel would carry
    source = base / "source"
    shutil.copytree(ROOT, source, ignore=shutil.ignore_patterns(*_NOT_SOURCES))
    build = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "-w",
            str(base),
            str(source),
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert build.returncode == 0, build.stdout + build.stderr
    (wheel,) = base.glob("snakectl-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    missing = [f for f in DATA if f not in names]
    assert not missing, f"the wheel lacks {missing}"
    venv = base / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    python = venv / "bin" / "python"
    install = subprocess.run(
        [str(python), "-m", "pip", "install", "--no-deps", "--no-index", str(wheel)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert install.returncode == 0, install.stdout + install.stderr
    site = subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    # the dependencies from this environment, after the fresh one's own site-packages
    (Path(site) / "_test_dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    env = dict(RERUN_ENV, PYTHONNOUSERSITE="1")
    env.pop("PYTHONPATH", None)
    return python, venv / "bin" / "snakectl", env, Path(site)


def _run(cmd, cwd, env, timeout=900):
    return subprocess.run(
        [str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout
    )


def test_the_wheel_holds_its_data_and_imports_from_the_fresh_environment(fresh, tmp_path):
    python, _, env, site = fresh
    r = _run(
        [python, "-c", "import snakectl.io.run, snakectl.plants.mujoco.model as m; print(m.MODELS_DIR)"],
        tmp_path,
        env,
    )
    assert r.returncode == 0, r.stderr
    models = Path(r.stdout.strip())
    assert models.is_relative_to(site) and not models.is_relative_to(ROOT), models
    assert (models / "scene.xml").is_file()


def test_the_wheel_lists_and_runs_a_shipped_mujoco_scenario_by_name(fresh, tmp_path):
    _, snakectl, env, site = fresh
    listed = _run([snakectl, "list", "scenarios"], tmp_path, env)
    assert listed.returncode == 0, listed.stderr
    assert "paper_section5_mujoco_fast" in listed.stdout and str(site) in listed.stdout
    r = _run(
        [snakectl, "run", "paper_section5_mujoco_fast", "--set", "duration=3", "--out", "fast"], tmp_path, env
    )
    assert r.returncode == 0, r.stdout + r.stderr
    s = json.loads((tmp_path / "fast" / "summary.json").read_text())
    assert s["completed"] and s["plant"] == "mujoco" and "slip" in s["metrics"]
    assert (tmp_path / "fast" / "recording.rrd").is_file()


def test_the_wheel_sweeps_a_study_of_two_points(fresh, tmp_path):
    _, snakectl, env, _ = fresh
    (tmp_path / "two.yaml").write_text(
        "name: two\nbase: paper_section5\nset: {duration: 2.0, outputs.figures: false}\n"
        "grid: {controller.k_g: [1.0, 2.0]}\n"
    )
    r = _run([snakectl, "sweep", "two.yaml", "--workers", "2", "--out", "study"], tmp_path, env)
    assert r.returncode == 0, r.stdout + r.stderr
    info = json.loads((tmp_path / "study" / "study.json").read_text())
    assert info["status"] == "completed" and info["counts"]["completed"] == 2, info["counts"]


def test_the_wheel_loads_the_environment(fresh, tmp_path):
    python, _, env, _ = fresh
    code = (
        "import numpy as np, snakectl, snakectl.envs as envs\n"
        "env = envs.load(duration=1.0)\n"
        "ts = env.reset()\n"
        "for _ in range(3):\n"
        "    ts = env.step(np.zeros(env.action_spec().shape))\n"
        "print(snakectl.__file__, env.task.scenario.spec.name, float(ts.reward))\n"
    )
    r = _run([python, "-c", code], tmp_path, env)
    assert r.returncode == 0, r.stderr
    where, name, _ = r.stdout.split()
    assert not Path(where).is_relative_to(ROOT) and name == "paper_section5_mujoco_fast", r.stdout
    assert os.path.commonpath([where, str(fresh[3])]) == str(fresh[3])
