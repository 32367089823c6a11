"""The shipped scenarios and studies: package data, named from any folder, listed, and a path that
exists always wins over a name."""

from __future__ import annotations

from pathlib import Path

import pytest
from hostile_cli import cli

from snakectl.analysis.slip import NON_SLIP_LATERAL_RMS_PCT, non_slip_verdict
from snakectl.io import shipped
from snakectl.io.errors import ScenarioError
from snakectl.io.loading import load_scenario
from snakectl.plants.mujoco.model import MODELS_DIR
from snakectl.study.points import load_study

from conftest import ROOT


def test_the_shipped_files_are_inside_the_package():
    package = ROOT / "snakectl"
    assert shipped.folder("scenario") == package / "scenarios"
    assert shipped.folder("study") == package / "studies"
    assert MODELS_DIR == package / "plants" / "mujoco" / "models" and (MODELS_DIR / "scene.xml").is_file()
    assert "paper_section5_mujoco_fast" in shipped.names() and "tf_size" in shipped.names("study")
    assert not (ROOT / "scenarios").exists() and not (ROOT / "models").exists()


def test_a_name_stands_for_the_shipped_file_and_a_path_that_exists_wins(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert load_scenario("paper_section5").path == shipped.folder("scenario") / "paper_section5.yaml"
    assert load_scenario("paper_section5.yaml").path.parent == shipped.folder("scenario")
    mine = (
        (shipped.folder("scenario") / "paper_section5.yaml")
        .read_text()
        .replace("name: paper_section5", "name: mine")
    )
    Path("paper_section5.yaml").write_text(mine)
    assert load_scenario("paper_section5.yaml").spec.name == "mine"  # the file in this folder
    assert load_scenario("paper_section5").spec.name == "paper_section5"  # no such file: the name
    assert shipped.shipped("sub/paper_section5") is None


def test_an_unknown_name_lists_the_shipped_ones():
    with pytest.raises(ScenarioError) as info:
        load_scenario("paper_section6")
    assert "paper_section5_mujoco_fast" in info.value.fix and "snakectl list" in info.value.fix
    with pytest.raises(ScenarioError) as info:
        load_study("no_such_study")
    assert "tf_size" in info.value.fix


def test_a_study_names_its_base_by_a_shipped_name_from_any_folder(tmp_path):
    study = tmp_path / "elsewhere" / "k.yaml"
    study.parent.mkdir()
    study.write_text(
        "name: k\nbase: paper_section5\nset: {duration: 1.0}\ngrid: {controller.k_g: [1.0, 2.0]}\n"
    )
    plan = load_study(study)
    assert plan.base == shipped.folder("scenario") / "paper_section5.yaml" and len(plan.points) == 2
    for name in shipped.names("study"):  # every shipped study names its base by name
        assert load_study(name).base.parent == shipped.folder("scenario")


def test_snakectl_list_names_every_shipped_file_with_its_plant(tmp_path):
    r = cli(tmp_path, "list")
    assert r.returncode == 0, r.stderr
    for entry in shipped.catalog("scenario") + shipped.catalog("study"):
        assert entry.name in r.stdout
    assert "paper_section5_mujoco_fast  mujoco" in r.stdout
    r = cli(tmp_path, "list", "studies", "--paths")
    assert str(shipped.folder("study") / "tf_size.yaml") in r.stdout and "circle" not in r.stdout


def test_the_non_slip_verdict_is_the_criterion_on_slip_and_lift_off():
    base = {"worst_wheel_lateral_rms_pct": 0.1, "liftoff_fraction_max": 0.0}
    assert non_slip_verdict(base)["holds"] is True
    assert (
        non_slip_verdict({**base, "worst_wheel_lateral_rms_pct": NON_SLIP_LATERAL_RMS_PCT})["holds"] is False
    )
    assert non_slip_verdict({**base, "liftoff_fraction_max": 1e-6})["holds"] is False
    assert non_slip_verdict({**base, "worst_wheel_lateral_rms_pct": None})["holds"] is None
