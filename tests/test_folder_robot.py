"""Data-folder robots: robot.toml + recordings, usable wherever a robot name is."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from dadyn import experiment
from dadyn.cli import app
from dadyn.data.io import write_recording
from dadyn.data.ranges import RangeWarning
from dadyn.errors import DadynError
from dadyn.experiment import Component, ExperimentConfig
from dadyn.folder_robot import (
    FolderRobot,
    FolderRobotError,
    check_feature_sets,
    descriptor_to_toml,
    is_robot_path,
    load_robot_file,
    resolve_robot,
    robot_label,
    validate_robot_params,
)
from dadyn.registry import PluginConfigError
from dadyn_microcat import MICROCAT_DESCRIPTOR
from dadyn_ucat import UCAT_DESCRIPTOR
from tests.data.factory import canonical_recording
from tests.importers.factory import LAB_MAPPING, lab_log

runner = CliRunner()


def _robot_folder(root: Path, name: str, n_fins: int = 4, features: str = "") -> Path:
    folder = root / name
    folder.mkdir(parents=True, exist_ok=True)
    base = UCAT_DESCRIPTOR if n_fins == 4 else MICROCAT_DESCRIPTOR
    d = base.model_copy(update={"name": name, "fins": base.fins[:n_fins]})
    (folder / "robot.toml").write_text(descriptor_to_toml(d) + features)
    return folder


def test_robot_toml_round_trips(tmp_path: Path) -> None:
    folder = _robot_folder(tmp_path, "bigbot")
    descriptor, features = load_robot_file(folder / "robot.toml")
    assert descriptor == UCAT_DESCRIPTOR.model_copy(update={"name": "bigbot"})
    assert features == {}
    text = (folder / "robot.toml").read_text()
    assert text.startswith('name = "bigbot"\n') and "[[fins]]" in text and "[sensors]" not in text


def test_the_name_defaults_to_the_folder(tmp_path: Path) -> None:
    folder = _robot_folder(tmp_path, "x")
    text = (folder / "robot.toml").read_text().replace('name = "x"\n', "")
    (tmp_path / "lab7").mkdir()
    (tmp_path / "lab7" / "robot.toml").write_text(text)
    assert load_robot_file(tmp_path / "lab7" / "robot.toml")[0].name == "lab7"


def test_bad_robot_toml_is_located(tmp_path: Path) -> None:
    folder = _robot_folder(tmp_path, "bigbot")
    path = folder / "robot.toml"
    text = path.read_text().replace("area = ", "aera = ", 1).replace("mass = ", "mass = -", 1)
    path.write_text(text + '\n[features]\nfin5_amp = "fin5_amps"\ntime = 1.0\n')
    with pytest.raises(FolderRobotError) as info:
        load_robot_file(path)
    assert str(info.value).splitlines() == [
        f"{path}: mass: Input should be greater than 0 (got -22.0)",
        f"{path}: fins[0].area: Field required",
        f"{path}: fins[0].aera: Extra inputs are not permitted (did you mean 'area'?)",
        f"{path}: features.fin5_amp: 'fin5_amps' is not a canonical column (did you mean "
        "'fin5_amp'?)",
        f"{path}: features.time: 'time' is not a canonical column",
    ]
    path.write_text("name = [\n")
    with pytest.raises(FolderRobotError) as info:
        load_robot_file(path)
    assert str(info.value).startswith(f"{path}: not valid TOML: ")


def test_not_a_robot_folder(tmp_path: Path) -> None:
    with pytest.raises(FolderRobotError) as info:
        resolve_robot(str(tmp_path / "none"))
    assert str(info.value) == f"{tmp_path / 'none'}: robot folder not found"
    (tmp_path / "logs").mkdir()
    with pytest.raises(FolderRobotError) as info:
        resolve_robot(str(tmp_path / "logs"))
    assert str(info.value) == (
        f"{tmp_path / 'logs'}: not a robot folder: it has no robot.toml (the robot's descriptor)"
    )


def test_what_a_reference_names(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    _robot_folder(tmp_path, "bigbot")
    (tmp_path / "microcat").mkdir()
    assert is_robot_path("./bigbot") and is_robot_path("labs/x") and is_robot_path("bigbot")
    assert not is_robot_path("ucat") and not is_robot_path("microcat")
    assert isinstance(resolve_robot("bigbot"), FolderRobot)
    assert resolve_robot("microcat").descriptor().name == "microcat"
    assert robot_label("./bigbot") == "bigbot" and robot_label("ucat") == "ucat"
    _robot_folder(tmp_path, "ucat")
    with pytest.raises(FolderRobotError) as info:
        resolve_robot("ucat")
    assert str(info.value) == (
        "'ucat' names both an installed robot plugin and the robot folder ./ucat; write ./ucat "
        "for the folder"
    )
    assert resolve_robot("./ucat").descriptor().name == "ucat"


def test_folder_params_are_validated_and_located(tmp_path: Path) -> None:
    folder = _robot_folder(tmp_path, "bigbot")
    with pytest.raises(PluginConfigError) as info:
        validate_robot_params(str(folder), {"data_dir": "x"}, loc="source")
    assert str(info.value) == (
        f"invalid parameters for robot folder {str(folder)!r}: "
        "source.params.data_dir: Extra inputs are not permitted (got 'x')"
    )
    assert validate_robot_params("ucat", {"minutes": 2}, loc="source").minutes == 2  # type: ignore[attr-defined]


def test_recordings_are_read_and_features_added(tmp_path: Path) -> None:
    features = '\n[features]\nfin3_amp = 0.0\nfin3_offset = "fin1_offset"\n'
    folder = _robot_folder(tmp_path, "smallbot", n_fins=2, features=features)
    (folder / "runs").mkdir()
    for k in range(2):
        rec = canonical_recording(f"run{k}", robot="smallbot", n_fins=2, seed=k)
        write_recording(rec, folder / "runs" / f"run{k}.parquet")
    robot = resolve_robot(str(folder), {"recordings": "runs"})
    recs = robot.recordings()
    assert [r.recording_id for r in recs] == ["run0", "run1"]
    table = recs[0].table
    assert (table["fin3_amp"] == 0.0).all()
    assert (table["fin3_offset"] == table["fin1_offset"]).all()
    assert robot.descriptor().n_fins == 2


def _import_lab(root: Path, robot: str, mapping: str, n_fins: int) -> None:
    """Five lab logs imported into ``labs/<robot>``, each at its own fin frequency (the
    scaler refuses a feature that is constant over the training recordings)."""
    folder = root / "labs" / robot
    (root / f"{robot}.toml").write_text(mapping)
    for k, split in enumerate(["train", "train", "val", "test", "test"]):
        log = root / f"{robot}-{k}.csv"
        frame = lab_log(600, seed=k + 10 * n_fins)
        frame["freq_hz"] = 1.0 + 0.25 * k
        frame.to_csv(log, index=False)
        res = runner.invoke(
            app,
            ["import", "csv", str(log), "--mapping", str(root / f"{robot}.toml"),
             "--out", str(folder), "--split", split],
        )  # fmt: skip
        assert res.exit_code == 0, res.output


@pytest.mark.slow
def test_dadyn_run_on_two_robot_folders(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    _robot_folder(tmp_path / "labs", "bigbot")
    small = _robot_folder(tmp_path / "labs", "smallbot", n_fins=2)
    mapping = LAB_MAPPING.replace('robot = "labbot"\n', "")
    _import_lab(tmp_path, "bigbot", mapping, 4)
    two_fins = "\n".join(ln for ln in mapping.splitlines() if not ln.startswith(("fin3", "fin4")))
    _import_lab(tmp_path, "smallbot", two_fins, 2)
    assert json.loads((small / "smallbot-0.json").read_text())["robot"] == "smallbot"

    args = ["run", "--source", "./labs/bigbot", "--target", "./labs/smallbot", "--epochs", "1",
            "--quiet", "--out", str(tmp_path / "run"), "-o", "train.batch_size=128"]  # fmt: skip
    res = runner.invoke(app, args)
    assert res.exit_code == 1
    assert res.stderr.strip() == (
        "error: robots 'bigbot' and 'smallbot' have different features: only 'bigbot' has "
        "fin3_amp, fin3_offset, fin4_amp, fin4_offset; map them for 'smallbot' in the "
        f"[features] table of {Path('labs/smallbot/robot.toml')}, e.g. fin3_amp = 0.0 (a "
        'constant) or fin3_amp = "fin1_amp" (a copy of another column)'
    )

    features = (
        '\n[features]\nfin3_amp = "fin1_amp"\nfin3_offset = "fin1_offset"\n'
        'fin4_amp = "fin2_amp"\nfin4_offset = "fin2_offset"\n'
    )
    (small / "robot.toml").write_text((small / "robot.toml").read_text() + features)
    res = runner.invoke(app, args, env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    assert "AE source head" in res.stdout
    manifest = json.loads((tmp_path / "run" / "manifest.json").read_text())
    assert manifest["config"]["source"]["name"] == "./labs/bigbot"


def test_resolve_config_accepts_robot_folders(tmp_path: Path) -> None:
    folder = _robot_folder(tmp_path, "bigbot")
    config = ExperimentConfig(source=Component(name=str(folder)))
    resolved = experiment.resolve_config(config)
    assert resolved.source == Component(name=str(folder), params={"recordings": "."})
    assert resolved.target.name == "microcat"


FEATURE_SETS = {
    "shared": {"n_fins": 4},
    "per-fin": {"n_fins": 4, "per_fin_freq": True},
    "two-fins": {"n_fins": 2},
}


def test_equal_feature_sets_pass() -> None:
    shared = [canonical_recording("a", **FEATURE_SETS["shared"])]  # type: ignore[arg-type]
    check_feature_sets(shared, shared, source_name="ucat", target_name="microcat")


@pytest.mark.parametrize(
    ("source", "target", "message"),
    [
        (
            ("ucat", "shared"),
            ("tri", "per-fin"),
            "'ucat' has fin_freq and 'tri' has fin1_freq, fin2_freq, fin3_freq, fin4_freq; give "
            "both the same frequency columns (one shared fin_freq, or fin{i}_freq for every "
            "fin), e.g. by importing one robot again with [columns.fin_freq] in its mapping",
        ),
        (
            ("tri", "two-fins"),
            ("ucat", "shared"),
            "only 'ucat' has fin3_amp, fin3_offset, fin4_amp, fin4_offset; map them onto one fin "
            "layout for 'tri' (a robot folder maps them in the [features] table of its "
            "robot.toml)",
        ),
    ],
    ids=["frequencies", "plugins"],
)
def test_feature_set_messages_for_plugins_and_frequencies(
    source: tuple[str, str], target: tuple[str, str], message: str
) -> None:
    recordings = [
        [canonical_recording(name, **FEATURE_SETS[kind])]  # type: ignore[arg-type]
        for name, kind in (source, target)
    ]
    with pytest.raises(DadynError) as info:
        check_feature_sets(*recordings, source_name=source[0], target_name=target[0])
    assert str(info.value) == (
        f"robots {source[0]!r} and {target[0]!r} have different features: {message}"
    )


def _shown_ratios(stdout: str) -> dict[str, str]:
    return dict(
        re.findall(r"│ (length|hull diameter|fin area|fin length|mass)\s+│\s+(\S+) │", stdout)
    )


def test_robots_show_takes_folders_for_both_robots(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    _robot_folder(tmp_path / "labs", "bigbot")
    orca_file = _robot_folder(tmp_path / "labs", "orca", n_fins=2) / "robot.toml"
    text = orca_file.read_text()
    orca_file.write_text(text.replace(f"mass = {MICROCAT_DESCRIPTOR.mass!r}", "mass = 3.0", 1))
    orca = load_robot_file(orca_file)[0]
    assert orca.mass == 3.0
    env = {"COLUMNS": "200"}
    for ref, vs, ratios in (
        ("./labs/bigbot", "microcat", UCAT_DESCRIPTOR.scale_ratios(MICROCAT_DESCRIPTOR)),
        ("ucat", "./labs/orca", UCAT_DESCRIPTOR.scale_ratios(orca)),
    ):
        res = runner.invoke(app, ["robots", "show", ref, "--vs", vs], env=env)
        assert res.exit_code == 0, res.output
        assert _shown_ratios(res.stdout) == {
            "length": f"{ratios.length:.2f}",
            "hull diameter": f"{ratios.diameter:.2f}",
            "fin area": f"{ratios.fin_area:.2f}",
            "fin length": f"{ratios.fin_length:.2f}",
            "mass": f"{ratios.mass:.2f}",
        }
    res = runner.invoke(app, ["robots", "show", "ucat", "--vs", "./labs/none"], env=env)
    assert res.exit_code == 1
    assert res.stderr.strip() == "error: ./labs/none: robot folder not found"


def test_recordings_validate_against_a_robot_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    _robot_folder(tmp_path, "smallbot", n_fins=2)
    write_recording(canonical_recording("r", n_fins=4, n_rows=20), tmp_path / "r.parquet")
    args = ["recordings", "validate", "r.parquet", "--robot"]
    res = runner.invoke(app, [*args, "./smallbot"])
    assert res.exit_code == 1
    assert "r.parquet: has 4 fins (fin1..fin4), robot 'smallbot' has 2" in res.stderr
    res = runner.invoke(app, [*args, "./nobot"])
    assert res.exit_code == 1
    assert res.stderr.strip() == "error: ./nobot: robot folder not found"


def _bigbot_with(tmp_path: Path, features: str = "") -> tuple[FolderRobot, Path]:
    """The robot folder 'bigbot' (U-CAT's descriptor) with one moving 500-row recording."""
    folder = _robot_folder(tmp_path, "bigbot", features=features)
    rec = canonical_recording("run1", robot="bigbot", n_rows=500)
    rec.table["gyro_z"] = 0.5 * np.sin(rec.table["time"])
    rec.table.loc[[100, 300], "gyro_z"] = 20.0
    path = write_recording(rec, folder / "run1.parquet")
    robot = resolve_robot(str(folder))
    assert isinstance(robot, FolderRobot)
    return robot, path


def test_a_folder_robots_range_warnings_are_issued(tmp_path: Path) -> None:
    """The range checks' warnings of a folder robot's recordings were dropped."""
    robot, path = _bigbot_with(tmp_path)
    with pytest.warns(RangeWarning) as caught:
        assert len(robot.recordings()) == 1
    assert max(f.frequency_range[1] for f in UCAT_DESCRIPTOR.fins) == 2.3
    assert [str(w.message) for w in caught] == [
        f"{path}: column 'gyro_z', row 100: gyro_z reaches 20, beyond 2π × 2.3 Hz, one turn "
        f"per stroke at robot 'bigbot''s highest fin frequency in 2 of 500 rows (rows 100, "
        "300); give angular rates in rad/s (deg/s × π/180) (may be real: a collision?)",
        f"{path}: column 'gyro_z', row 100: single-sample spikes (robust z-score of the steps "
        "into and out of them > 50) in 2 of 500 rows (rows 100, 300); remove them at the "
        "source, or re-import the log (the importer drops spikes before resampling)",
    ]


def test_a_folder_robots_features_are_range_checked(tmp_path: Path) -> None:
    """A [features] constant in degrees was added to the recordings unchecked."""
    features = '\n[features]\nfin3_amp = 54.0\nfin3_offset = "fin1_offset"\n'
    folder = _robot_folder(tmp_path, "smallbot", n_fins=2, features=features)
    write_recording(canonical_recording("run1", robot="smallbot", n_fins=2), folder / "r.csv")
    with pytest.raises(FolderRobotError) as info:
        resolve_robot(str(folder)).recordings()
    assert str(info.value) == (
        f"{folder / 'robot.toml'}: features.fin3_amp: recording 'run1': fin3_amp reaches 54, "
        "beyond ±2π in 50 of 50 rows (rows 0, 1, 2, 3, 4, ...); give angles in radians "
        "(degrees × π/180)"
    )
