"""Names are data, not paths: robot, recording, cell and run-folder names cannot leave their
folder (issue 25 item 1)."""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from dadyn.cli import app
from dadyn.data.io import write_recording
from dadyn.data.validate import validate_recording
from dadyn.folder_robot import FolderRobotError, descriptor_to_toml, load_robot_file
from dadyn.importers.errors import SourceError
from dadyn.importers.pipeline import _target
from dadyn.names import UnsafeNameError, file_stem, name_problem, safe_name
from dadyn_ucat import UCAT_DESCRIPTOR
from tests.data.factory import canonical_recording
from tests.data.fuzzing import FUZZ

runner = CliRunner()

HOSTILE = [
    "../../../x/y",
    "..",
    ".",
    ".hidden",
    "a/b",
    "a\\b",
    "",
    "   ",
    "a\x00b",
    "a\nb",
    "evil\u202egnp.exe",
    "a\u2066b",
    "x" * 300,
    " lead",
]


@pytest.mark.parametrize("value", HOSTILE)
def test_hostile_names_are_refused_with_the_source_and_fix(value: str) -> None:
    with pytest.raises(UnsafeNameError) as info:
        safe_name("robot name", value, "labs/x/robot.toml", "name")
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith("labs/x/robot.toml: name: robot name ")
    assert "use letters, digits" in message


@pytest.mark.parametrize("value", ["ucat", "microcat@0.5", "AE source head", "lab_7-b.v2"])
def test_plain_names_pass_unchanged(value: str) -> None:
    assert safe_name("robot name", value, "x") == value


def test_file_stem_escapes_what_it_labels() -> None:
    assert file_stem("../../etc/passwd") == "etc_passwd"
    assert file_stem("a..b") == "a.b"
    assert file_stem("...", "recording") == "recording"


def _robot_toml(folder: Path, name: str | None) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    text = descriptor_to_toml(UCAT_DESCRIPTOR.model_copy(update={"name": "placeholder"}))
    first, rest = text.split("\n", 1)
    assert first == 'name = "placeholder"'
    quoted = json.dumps(name, ensure_ascii=False).replace("\x7f", "\\u007f")
    head = "" if name is None else f"name = {quoted}\n"
    (folder / "robot.toml").write_text(head + rest)
    return folder / "robot.toml"


def test_a_robot_toml_name_with_separators_is_refused(tmp_path: Path) -> None:
    path = _robot_toml(tmp_path / "bigbot", "../../../x/y")
    with pytest.raises(FolderRobotError) as info:
        load_robot_file(path)
    assert str(info.value).startswith(f"{path}: name: robot name '../../../x/y' contains a path")


def test_a_hidden_folder_name_is_refused_as_the_default_name(tmp_path: Path) -> None:
    path = _robot_toml(tmp_path / ".bigbot", None)
    with pytest.raises(FolderRobotError, match=r"name \(the folder's; robot.toml sets none\)"):
        load_robot_file(path)


def test_recordings_validate_refuses_what_run_refuses(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    _robot_toml(tmp_path / "bigbot", "../../../x/y")
    write_recording(canonical_recording("r1", n_rows=20), tmp_path / "bigbot" / "r1.parquet")
    res = runner.invoke(app, ["recordings", "validate", "bigbot"])
    assert res.exit_code == 1
    assert "robot name '../../../x/y' contains a path separator" in res.stderr
    res = runner.invoke(app, ["run", "--source", "./bigbot", "--epochs", "1"])
    assert res.exit_code == 1
    assert "robot name '../../../x/y' contains a path separator" in res.stderr
    assert not (tmp_path.parent / "x").exists() and not Path("runs").exists()


def test_the_default_run_folder_name_is_guarded(monkeypatch: pytest.MonkeyPatch) -> None:
    from dadyn.cli.run import _run_dir
    from dadyn.experiment import ExperimentConfig, resolve_config

    monkeypatch.setattr("dadyn.folder_robot.robot_label", lambda ref, robot=None: "../../x")
    with pytest.raises(UnsafeNameError, match=re.escape("run folder name '../../x-to-../../x-")):
        _run_dir(resolve_config(ExperimentConfig()), None, False, False)


def test_compare_and_curve_default_folders_use_display_names(tmp_path: Path) -> None:
    from dadyn.cli.compare import default_folder

    assert default_folder("compare", "ucat", "microcat") == Path("runs/compare-ucat-to-microcat")
    _robot_toml(tmp_path / "bigbot", "bigbot")
    folder = default_folder("curve", str(tmp_path / "bigbot"), "microcat")
    assert folder == Path("runs/curve-bigbot-to-microcat")


def test_a_sidecar_recording_id_that_is_a_path_is_refused() -> None:
    rec = canonical_recording("../escape", n_rows=20)
    problems = [str(p) for p in validate_recording(rec, source="r.csv", sidecar="r.json")]
    assert any(p.startswith("r.json: recording_id: recording id '../escape'") for p in problems)


def test_the_importer_routes_recording_ids_through_the_one_check(tmp_path: Path) -> None:
    with pytest.raises(SourceError, match="--recording-id: recording id 'a/b' contains a path"):
        _target(tmp_path / "log.csv", "a/b", tmp_path, "parquet", False)


def test_a_compare_cell_name_is_guarded() -> None:
    from dadyn.compare.plan import Cell
    from dadyn.experiment import ExperimentConfig

    cell = Cell("../up", "cnn", "full", 0, ExperimentConfig())
    with pytest.raises(UnsafeNameError, match=re.escape("compare cell name '../up-cnn-seed0'")):
        _ = cell.key


_NAME_CHARS = st.characters(codec="utf-8", exclude_categories=("Cs",))


@settings(FUZZ, max_examples=150)
@given(name=st.text(_NAME_CHARS, max_size=40) | st.sampled_from(HOSTILE))
def test_fuzz_any_accepted_robot_toml_name_stays_inside_the_parent(
    tmp_path_factory: pytest.TempPathFactory, name: str
) -> None:
    root = tmp_path_factory.mktemp("fuzz")
    path = _robot_toml(root / "lab", name)
    try:
        descriptor, _ = load_robot_file(path)
    except FolderRobotError as exc:
        assert "\n" not in str(exc)
        assert name_problem(name) is not None
        return
    parent = (root / "runs").resolve()
    target = (parent / descriptor.name).resolve()
    assert target.parent == parent
    assert os.sep not in descriptor.name and descriptor.name == name
