"""The command line, as a user meets it."""

from __future__ import annotations

import re

import pytest
import typer
from typer.testing import CliRunner

from dadyn import __version__
from dadyn import registry as reg
from dadyn.cli import app
from dadyn.data.validate import RecordingError

runner = CliRunner()


def invoke(*args: str):
    return runner.invoke(app, list(args), env={"COLUMNS": "200"})


def test_version() -> None:
    res = invoke("--version")
    assert res.exit_code == 0
    assert res.stdout.strip() == f"dadyn {__version__}"


def test_plugins_list_shows_builtin_robots() -> None:
    res = invoke("plugins", "list")
    assert res.exit_code == 0
    for word in ("ucat", "microcat", "dadyn_ucat:UCat", "dadyn_microcat:MicroCat"):
        assert word in res.stdout


def test_plugins_list_unknown_group() -> None:
    res = invoke("plugins", "list", "robts")
    assert res.exit_code == 1
    assert res.stderr.strip() == (
        "error: unknown plugin group 'robts'; groups: robots, encoders, aligners, probes, scalers, "
        "executors, rows, presets, formats. "
        "Did you mean 'robots'?"
    )


def test_plugins_show() -> None:
    res = invoke("plugins", "show", "ucat")
    assert res.exit_code == 0
    assert "dadyn_ucat.robot.UCat" in res.stdout
    for param in ("data_dir", "seed", "minutes"):
        assert param in res.stdout


def test_plugins_show_unknown() -> None:
    res = invoke("plugins", "show", "mcrocat")
    assert res.exit_code == 1
    everything = sorted({n for r in reg.REGISTRIES.values() for n in r.names()})
    assert res.stderr.strip() == (
        f"error: unknown plugin 'mcrocat'; installed: {', '.join(everything)}. "
        "Did you mean 'microcat'?"
    )


def test_doctor_ok() -> None:
    res = invoke("plugins", "doctor")
    assert res.exit_code == 0
    assert "all plugins load" in res.stdout


@pytest.mark.parametrize(
    ("source", "reason"),
    [
        ("raise ImportError('missing native library')\n", "ImportError: missing native library"),
        ("import sys\nsys.exit(3)\n", "it called sys.exit(3) at import"),
    ],
)
def test_doctor_reports_broken_and_other_commands_still_work(fake_dist, source, reason) -> None:
    fake_dist(
        "broken-plugin", {"dadyn.robots": {"broken": "cli_broken:Broken"}}, {"cli_broken": source}
    )
    res = invoke("plugins", "doctor")
    assert res.exit_code == 1
    assert "broken" in res.stdout
    assert res.stderr.strip() == (
        "broken: robots plugin 'broken' (cli_broken:Broken, from broken-plugin) failed to "
        f"import: {reason}"
    )
    assert invoke("plugins", "list").exit_code == 0
    assert invoke("robots", "show", "ucat").exit_code == 0


def test_robots_show_vs_prints_the_paper_ratios() -> None:
    res = invoke("robots", "show", "ucat", "--vs", "microcat")
    assert res.exit_code == 0
    assert "scale ratios" in res.stdout
    for label, value in (
        ("length", "3.33"),
        ("hull diameter", "2.50"),
        ("fin area", "4.00"),
        ("mass", "14.67"),
    ):
        assert re.search(rf"│ {label}\s+│\s+{re.escape(value)} │", res.stdout), label
    assert "mass [kg]" in res.stdout
    assert "front_left" in res.stdout


def test_robots_show_unknown() -> None:
    res = invoke("robots", "show", "ucta")
    assert res.exit_code == 1
    assert res.stderr.strip() == (
        "error: unknown robots plugin 'ucta'; installed: microcat, ucat. Did you mean 'ucat'?"
    )


def test_robots_show_scaled_copy_follows_the_similarity_powers() -> None:
    res = invoke("robots", "show", "ucat", "-o", "scale=0.5", "--vs", "microcat")
    assert res.exit_code == 0, res.output
    assert "ucat@0.5" in res.stdout
    # U-CAT / Micro-CAT at s = 1 (test above), times s for lengths, s² areas, s³ mass
    for label, value in (
        ("length", 3.333 * 0.5),
        ("hull diameter", 2.5 * 0.5),
        ("fin area", 4.0 * 0.25),
        ("mass", 14.67 * 0.125),
    ):
        assert re.search(rf"│ {label}\s+│\s+{value:.2f} │", res.stdout), label
    assert re.search(r"│ length \[m\]\s+│\s+0\.25 │", res.stdout)


@pytest.mark.parametrize(
    ("override", "lines"),
    [
        (
            "scale=-1",
            [
                "error: invalid parameters for robots plugin 'ucat': "
                "robot.params.scale: Input should be greater than 0 (got -1)",
            ],
        ),
        (
            "scale=big",
            [
                "error: invalid parameters for robots plugin 'ucat': "
                "robot.params.scale: Input should be a valid number, unable to parse string "
                "as a number (got 'big')",
            ],
        ),
        (
            "sclae=0.5",
            [
                "error: invalid parameters for robots plugin 'ucat': "
                "robot.params.sclae: Extra inputs are not permitted (did you mean 'scale'?)",
            ],
        ),
        ("scale", ["error: override 'scale' is not of the form key=value; give scale=<value>"]),
        (
            "scale=0.13",
            [
                "error: robot 'ucat': scale 0.13 makes its fins beat at up to 6.38 Hz, more than "
                "1/8 of its 50 Hz sample rate; use a scale of at least 0.136"
            ],
        ),
    ],
)
def test_robots_show_bad_override(override: str, lines: list[str]) -> None:
    res = invoke("robots", "show", "ucat", "-o", override)
    assert res.exit_code == 1
    assert res.stderr.strip().splitlines() == lines


@pytest.mark.parametrize("args", [("plugins",), ("robots",), ()])
def test_bare_groups_show_help(args: tuple[str, ...]) -> None:
    res = invoke(*args)
    assert "Usage" in res.output


def _write(folder, rec, name: str) -> None:
    from dadyn.data.io import write_recording

    write_recording(rec, folder / name, validate=False)


def test_recordings_validate_ok_and_bad(tmp_path) -> None:
    from tests.data.factory import canonical_recording

    good = canonical_recording("good", n_rows=20)
    _write(tmp_path, good, "good.parquet")
    res = invoke("recordings", "validate", str(tmp_path / "good.parquet"))
    assert res.exit_code == 0, res.output
    assert f"ok   {tmp_path / 'good.parquet'} (20 rows" in res.stdout

    bad = canonical_recording("bad", n_rows=20)
    bad.table.loc[5, "time"] = bad.table.loc[3, "time"]
    _write(tmp_path, bad, "bad.csv")
    res = invoke("recordings", "validate", str(tmp_path))
    assert res.exit_code == 1
    assert f"{tmp_path / 'bad.csv'}: column 'time', row 5: time does not increase" in res.stderr
    assert res.stderr.strip().endswith("error: 1 of 2 recording(s) failed validation")


def test_recordings_validate_refuses_what_reading_for_a_run_refuses(tmp_path) -> None:
    from dadyn.data.io import read_recording
    from tests.data.factory import canonical_recording

    _write(tmp_path, canonical_recording("one", n_rows=1), "one.parquet")
    res = invoke("recordings", "validate", str(tmp_path / "one.parquet"))
    assert res.exit_code == 1
    line = (
        f"{tmp_path / 'one.parquet'}: the table has 1 row; a recording needs at least 2 "
        "(one time step)"
    )
    assert line in res.stderr
    with pytest.raises(RecordingError) as err:
        read_recording(tmp_path / "one.parquet")
    assert str(err.value) == line


def test_recordings_validate_fin_count_against_robot(tmp_path) -> None:
    from tests.data.factory import canonical_recording

    _write(tmp_path, canonical_recording("three", n_rows=20, n_fins=3), "three.parquet")
    res = invoke("recordings", "validate", str(tmp_path / "three.parquet"))
    assert res.exit_code == 1
    assert "has 3 fins (fin1..fin3), robot 'ucat' has 4" in res.stderr


def test_recordings_validate_unknown_robot_is_noted(tmp_path) -> None:
    from tests.data.factory import canonical_recording

    _write(tmp_path, canonical_recording("x", robot="nobot", n_rows=20), "x.parquet")
    res = invoke("recordings", "validate", str(tmp_path / "x.parquet"))
    assert res.exit_code == 0
    assert "note: robot 'nobot' is not installed" in res.stderr


def _smallbot(folder) -> str:
    """A robot folder ``folder`` named 'smallbot' with Micro-CAT's figures; its robot.toml."""
    from dadyn.folder_robot import descriptor_to_toml
    from dadyn_microcat import MICROCAT_DESCRIPTOR

    folder.mkdir()
    toml = folder / "robot.toml"
    toml.write_text(descriptor_to_toml(MICROCAT_DESCRIPTOR.model_copy(update={"name": "smallbot"})))
    return str(toml)


def test_recordings_validate_uses_the_folders_robot_toml(tmp_path) -> None:
    import numpy as np

    from tests.data.factory import canonical_recording

    toml = _smallbot(tmp_path / "smallbot")
    good = canonical_recording("good", robot="smallbot", n_rows=20)
    _write(tmp_path / "smallbot", good, "good.parquet")
    bad = canonical_recording("deg", robot="smallbot", n_rows=20)
    bad.table["fin1_amp"] = np.degrees(bad.table["fin1_amp"])
    _write(tmp_path / "smallbot", bad, "deg.parquet")
    res = invoke("recordings", "validate", str(tmp_path / "smallbot"))
    assert res.exit_code == 1
    assert "not installed" not in res.stderr
    assert f"ok   {tmp_path / 'smallbot' / 'good.parquet'} (20 rows" in res.stdout
    assert "robot smallbot" in res.stdout
    line = next(x for x in res.stderr.splitlines() if x.startswith("FAIL"))
    assert line.startswith(
        f"FAIL {tmp_path / 'smallbot' / 'deg.parquet'}: column 'fin1_amp', row 0"
    )
    assert "amplitude_range [0, 0.96] rad of fin 'front_left' of robot 'smallbot'" in line
    res = invoke("recordings", "validate", str(tmp_path / "smallbot" / "good.parquet"))
    assert res.exit_code == 0 and "not installed" not in res.stderr
    assert toml.endswith("robot.toml")


def test_recordings_validate_refuses_a_sidecar_of_another_robot(tmp_path) -> None:
    from tests.data.factory import canonical_recording

    toml = _smallbot(tmp_path / "smallbot")
    _write(tmp_path / "smallbot", canonical_recording("u", robot="ucat", n_rows=20), "u.csv")
    res = invoke("recordings", "validate", str(tmp_path / "smallbot"))
    assert res.exit_code == 1
    assert (
        f"FAIL {tmp_path / 'smallbot' / 'u.json'}: field 'robot' is 'ucat', but the recording "
        f"is read as robot 'smallbot' ({toml}); fix the sidecar's robot or move the recording "
        "to its robot's folder"
    ) in res.stderr


def test_recordings_validate_prints_range_warnings(tmp_path) -> None:
    from tests.data.factory import canonical_recording

    rec = canonical_recording("s", n_rows=200)
    rec.table.loc[50, "acc_y"] = 20.0
    _write(tmp_path, rec, "s.parquet")
    res = invoke("recordings", "validate", str(tmp_path / "s.parquet"))
    assert res.exit_code == 0, res.output
    assert (
        f"warning: {tmp_path / 's.parquet'}: column 'acc_y', row 50: single-sample spikes"
        in res.stderr
    )


def test_recordings_validate_missing_path(tmp_path) -> None:
    res = invoke("recordings", "validate", str(tmp_path / "nope.csv"))
    assert res.exit_code == 1
    assert res.stderr.strip() == f"error: {tmp_path / 'nope.csv'}: no such file or folder"


def _demo_app() -> typer.Typer:
    """Two commands under the CLI's root group: one raises what it is told to."""
    from dadyn.cli.errors import ErrorReportingGroup
    from dadyn.errors import Issue
    from dadyn.train import TrainingDivergedError

    demo = typer.Typer(cls=ErrorReportingGroup)
    errors: dict[str, Exception] = {
        "recording": RecordingError([Issue("a.csv", None, "m", row=3), Issue("b.json", None, "n")]),
        "plugin": reg.UnknownPluginError("unknown robots plugin 'x'"),
        "diverged": TrainingDivergedError("the loss is nan at epoch 3"),
        "exists": FileExistsError("runs/r already holds results"),
        "bug": KeyError("model"),
    }

    @demo.command()
    def fail(kind: str) -> None:
        raise errors[kind]

    @demo.command()
    def ok() -> None:
        typer.echo("fine")

    return demo


@pytest.mark.parametrize(
    ("kind", "line"),
    [
        ("recording", "a.csv: row 3: m\nb.json: n"),
        ("plugin", "unknown robots plugin 'x'"),
        ("diverged", "the loss is nan at epoch 3"),
        ("exists", "runs/r already holds results"),
    ],
)
def test_the_root_group_prints_dadyn_errors_as_one_error_line(kind: str, line: str) -> None:
    res = runner.invoke(_demo_app(), ["fail", kind])
    assert res.exit_code == 1
    assert res.stderr == f"error: {line}\n"
    assert isinstance(res.exception, SystemExit)


def test_a_bug_is_one_line_with_its_traceback_saved(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("DADYN_CACHE_DIR", str(tmp_path))
    res = runner.invoke(_demo_app(), ["fail", "bug"])
    assert res.exit_code == 70
    (line,) = res.stderr.splitlines()
    assert line.startswith("error: internal error (KeyError: 'model'); this is a bug in dadyn")
    (saved,) = (tmp_path / "tracebacks").iterdir()
    assert f"the traceback is in {saved}" in line
    text = saved.read_text()
    assert "Traceback (most recent call last)" in text and "KeyError: 'model'" in text


def test_a_bare_value_error_is_a_bug_not_a_user_error(tmp_path, monkeypatch) -> None:
    from dadyn.cli.errors import is_user_error
    from dadyn.compare import CompareError
    from dadyn.train import TrainingDivergedError

    assert not is_user_error(ValueError("an internal check"))
    for exc in (
        reg.UnknownPluginError("x"),
        CompareError("y"),
        TrainingDivergedError("z"),
        RecordingError("a.csv: m"),
    ):
        assert is_user_error(exc), exc


def test_the_root_group_lets_usage_errors_through() -> None:
    demo = _demo_app()
    res = runner.invoke(demo, ["fail"])
    assert res.exit_code == 2
    assert "Missing argument" in res.stderr and "error:" not in res.stderr


def test_compare_prints_the_baselines_once_and_the_aligned_rows_per_aligner() -> None:
    from types import SimpleNamespace

    import pandas as pd
    from rich.console import Console

    from dadyn.cli.compare import _rmse_table

    def row(model: str, aligner: str, value: float) -> dict[str, object]:
        figures = {f"rmse_{c}_{s}": value for c in ("vx", "vy", "wz") for s in ("mean", "std")}
        return {"model": model, "aligner": aligner, "encoder": "cnn", "variant": "full", **figures}

    table = pd.DataFrame(
        [
            row("target-only", "mmd", 0.01),
            row("AE source head", "mmd", 0.03),
            row("target-only", "none", 0.01),
            row("AE source head", "none", 0.04),
        ]
    )
    console = Console(width=200, record=True)
    cells = [SimpleNamespace(config=SimpleNamespace(scaler=SimpleNamespace(name="similarity")))]
    console.print(_rmse_table(SimpleNamespace(table=table, cells=cells), "labels"))
    text = console.export_text()
    assert "every row (similarity scaling)" in text
    lines = [ln for ln in text.splitlines() if "cnn" in ln]
    assert [ln.split("│")[1:3] for ln in lines] == [
        [" target-only    ", " any     "],
        [" AE source head ", " mmd     "],
        [" AE source head ", " none    "],
    ]


def test_plugins_show_lists_every_allowed_value() -> None:
    from pathlib import Path
    from typing import Literal

    from dadyn.cli.plugins import type_text

    assert (
        type_text(Literal["source", "pooled", "per-robot"]) == "'source' | 'pooled' | 'per-robot'"
    )
    assert type_text(Path | None) == "Path | None"
    assert type_text(tuple[float, ...]) == "tuple[float, ...]"
    res = runner.invoke(app, ["plugins", "show", "similarity"], env={"COLUMNS": "300"})
    assert res.exit_code == 0, res.output
    assert "'frequency' | 'speed-over-length'" in res.stdout
    assert "'source' | 'pooled' | 'per-robot'" in res.stdout
