"""A robot's twin: built from a descriptor (plugin or folder), simulated and cached like a
built-in, randomised per recording, refused when it swims implausibly; `dadyn simulate` on it;
``twin:REF`` through the one robot resolver and in a run's config."""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import dadyn.sim.dataset as ds
from dadyn.cli import app
from dadyn.config_file import experiment_config
from dadyn.folder_robot import (
    FolderRobotError,
    descriptor_to_toml,
    is_robot_path,
    load_robot_file,
    resolve_robot,
    robot_label,
    validate_robot_params,
)
from dadyn.registry import PluginConfigError
from dadyn.sim import plan as sim_plan
from dadyn.sim.derive import TwinError
from dadyn.sim.simulate import canonical_columns, config_hash, short_hash
from dadyn.sim.twin import TwinConfig, TwinRobot, twin_spec

from .helpers import ROBOTS

runner = CliRunner()


@pytest.fixture
def short_plan(monkeypatch: pytest.MonkeyPatch) -> None:
    """Validation and test recordings of 6 s, so that a whole dataset takes a second."""
    monkeypatch.setattr(sim_plan, "DEFAULT_SPLITS", sim_plan.SplitMinutes(val=0.1, test=0.1))


def _folder(tmp_path: Path, hydrodynamics: str = "") -> Path:
    folder = tmp_path / "bigbot"
    folder.mkdir()
    descriptor = ROBOTS["microcat"][0].model_copy(update={"name": "bigbot"})
    text = descriptor_to_toml(descriptor)
    (folder / "robot.toml").write_text(text + hydrodynamics, encoding="utf-8")
    return folder


def test_twin_of_a_plugin_keeps_its_descriptor_under_its_own_name() -> None:
    descriptor, hand = ROBOTS["ucat"]
    spec = twin_spec("twin:ucat")
    assert spec.descriptor.name == "ucat-twin"
    assert spec.descriptor.sensors == descriptor.sensors
    assert spec.descriptor.fins == descriptor.fins
    assert spec.derived.nominal() != hand
    assert all(f.source == "derived" for f in spec.derived.figures.values())


def test_a_folders_hydrodynamics_table_overrides_the_rules(tmp_path: Path) -> None:
    folder = _folder(tmp_path, "\n[hydrodynamics]\nthrust_coefficient = 0.45\nbg = 0.006\n")
    spec = twin_spec(str(folder))
    nominal = spec.derived.nominal()
    assert (nominal.thrust_coefficient, nominal.bg) == (0.45, 0.006)
    assert spec.derived.figures["bg"].source == "stated"
    assert spec.source == str(folder / "robot.toml")


def test_a_hydrodynamics_entry_that_is_not_a_table_is_refused(tmp_path: Path) -> None:
    folder = _folder(tmp_path)
    toml = folder / "robot.toml"
    toml.write_text("hydrodynamics = 3\n" + toml.read_text(encoding="utf-8"), encoding="utf-8")
    with pytest.raises(FolderRobotError, match="hydrodynamics: must be a table"):
        load_robot_file(toml)


def test_twin_dataset_is_canonical_cached_and_randomised(short_plan: None, tmp_path: Path) -> None:
    config = TwinConfig(minutes=0.2, seed=5, cache_dir=tmp_path / "cache", randomise=True)
    robot = TwinRobot(config, ref="twin:microcat")
    recs = robot.recordings()
    assert [r.meta.split for r in recs].count("test") == 3
    for rec in recs:
        assert list(rec.table.columns) == canonical_columns(4)
        assert rec.meta.robot == "microcat-twin"
        assert np.isfinite(rec.table[["true_vx", "true_vy", "true_wz"]]).all(axis=None)
        for column in ("vx", "clean_vx", "pose_x"):
            assert np.isfinite(rec.table[column]).any()
    (folder,) = (tmp_path / "cache").iterdir()
    manifest = json.loads((folder / "dataset.json").read_text(encoding="utf-8"))
    twin = manifest["twin"]
    assert twin["randomise"] is True
    drag = [h["drag_coefficients"] for h in twin["hydrodynamics"].values()]
    assert len({tuple(d) for d in drag}) == len(recs)
    low, high = (twin["ranges"]["drag_coefficients"][k] for k in ("low", "high"))
    assert np.all((np.array(drag) >= low) & (np.array(drag) <= high))
    hashes = {r.meta.provenance["config_hash"] for r in recs}
    assert len(hashes) == len(recs)
    again = TwinRobot(config, ref="twin:microcat").recordings()
    assert all(a.table.equals(b.table) for a, b in zip(recs, again, strict=True))
    assert len(list((tmp_path / "cache").iterdir())) == 1


def test_a_twin_that_swims_implausibly_is_refused_and_not_cached(tmp_path: Path) -> None:
    folder = _folder(tmp_path, "\n[hydrodynamics]\nthrust_coefficient = 0.002\n")
    config = TwinConfig(minutes=0.2, cache_dir=tmp_path / "cache")
    with pytest.raises(TwinError) as info:
        TwinRobot(config, ref=str(folder)).recordings()
    message = str(info.value)
    assert message.startswith(f"{folder / 'robot.toml'}: twin: recording 'train-000': simulated ")
    assert "is outside the plausible 0.2–3 BL/s" in message
    assert not (tmp_path / "cache").exists()


def test_a_builtin_datasets_key_is_unchanged_by_the_twin_parameter() -> None:
    descriptor, hydro = ROBOTS["ucat"]
    plan = ds.dataset_plan(20.0, 0, robot="ucat")
    old = short_hash(
        {
            "config": config_hash(descriptor, hydro),
            "seed": 0,
            "minutes": 20.0,
            "plan": [asdict(p) for p in plan],
        }
    )
    assert ds.dataset_key(descriptor, hydro, minutes=20.0, seed=0) == old


def test_cli_simulates_a_folders_twin(short_plan: None, tmp_path: Path) -> None:
    folder = _folder(tmp_path)
    out = tmp_path / "out"
    args = ["simulate", str(folder), "--minutes", "0.2", "--out", str(out), "--workers", "1"]
    res = runner.invoke(app, [*args, "--randomise", "--seed", "2"], env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    assert "bigbot-twin: 5 recordings" in res.stdout
    manifest = json.loads((out / "dataset.json").read_text(encoding="utf-8"))
    assert manifest["twin"]["randomise"] is True
    assert manifest["twin"]["of"] == str(folder / "robot.toml")
    assert set(manifest["twin"]["ranges"]) >= {"drag_coefficients", "inertia", "bg"}


def test_cli_refuses_randomise_for_a_plugin_and_bad_twin_params(tmp_path: Path) -> None:
    res = runner.invoke(app, ["simulate", "ucat", "--randomise", "--out", str(tmp_path)])
    assert res.exit_code == 1
    assert res.stderr.strip() == (
        "error: --randomise draws a twin's figures; give twin:ucat (the twin derived from "
        "ucat's descriptor) or a robot folder"
    )
    res = runner.invoke(app, ["simulate", "twin:ucat", "-o", "scale=2", "--out", str(tmp_path)])
    assert res.exit_code == 1
    assert "invalid parameters for the twin 'twin:ucat'" in res.stderr
    assert "robot.params.scale: Extra inputs are not permitted (got 2)" in res.stderr


def test_the_one_resolver_builds_twins(tmp_path: Path) -> None:
    robot = resolve_robot("twin:microcat", {"minutes": 1, "randomise": True})
    assert isinstance(robot, TwinRobot)
    assert robot.config.randomise and robot.config.minutes == 1
    assert robot_label("twin:microcat", robot) == "microcat-twin"
    folder = _folder(tmp_path)
    assert robot_label(f"twin:{folder}") == "bigbot-twin"
    assert not is_robot_path(f"twin:{folder}")
    with pytest.raises(PluginConfigError) as info:
        validate_robot_params("twin:ucat", {"scale": 2}, loc="source")
    assert "source.params.scale: Extra inputs are not permitted (got 2)" in str(info.value)
    with pytest.raises(PluginConfigError, match="a twin is simulated"):
        resolve_robot("twin:ucat", {"data_dir": str(tmp_path)})


def test_a_run_config_takes_a_twin_source_with_the_cache_dir(tmp_path: Path) -> None:
    cfg = experiment_config(
        None,
        {"source.name": "twin:microcat"},
        ["source.params.randomise=true"],
        cache_dir=tmp_path,
    )
    assert cfg.source.name == "twin:microcat"
    assert cfg.source.params["randomise"] is True
    assert cfg.source.params["cache_dir"] == str(tmp_path)


@pytest.mark.slow
def test_curve_runs_with_a_twin_source(short_plan: None, tmp_path: Path) -> None:
    """`dadyn curve --source twin:microcat` simulates and caches the twin like a built-in."""
    out, cache = tmp_path / "curve", tmp_path / "cache"
    args = [
        "curve", "--source", "twin:microcat", "--target", "microcat", "--rows", "baselines",
        "--minutes", "0.5", "--seeds", "1", "--workers", "1", "--quiet", "--out", str(out),
        "--cache-dir", str(cache), "-o", "source.params.minutes=1", "-o",
        "target.params.minutes=1", "-o", "source.params.randomise=true",
    ]  # fmt: skip
    res = runner.invoke(app, args, env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    assert (out / "curve.csv").is_file()
    names = sorted(p.name.rsplit("-", 1)[0] for p in cache.iterdir())
    assert names == ["microcat", "microcat-twin"]
