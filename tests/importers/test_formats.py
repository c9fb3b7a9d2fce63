"""Input formats are plugins: every installed one conforms, broken ones are caught, and a third
party's reader becomes ``dadyn import <name>`` without a change to dadyn."""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from dadyn import registry as reg
from dadyn.cli import app
from dadyn.importers import import_log
from dadyn.importers.format import InputFormat
from dadyn.importers.formats import CsvFormat
from dadyn.importers.mapping import ImportMapping
from dadyn.importers.signals import SourceData
from dadyn.plugin import Plugin
from dadyn.testing import check_format
from tests.conftest import FakeDist
from tests.importers.factory import (
    BAG_MAPPING,
    LAB_MAPPING,
    BagSpec,
    lab_log,
    write_bag,
    write_mcap,
)

runner = CliRunner()
ENV = {"COLUMNS": "200"}


def _csv(root: Path) -> tuple[Path, str]:
    lab_log().to_csv(root / "lab.csv", index=False)
    return root / "lab.csv", LAB_MAPPING


def _parquet(root: Path) -> tuple[Path, str]:
    lab_log().to_parquet(root / "lab.parquet", index=False)
    return root / "lab.parquet", LAB_MAPPING


def _rosbag(root: Path) -> tuple[Path, str]:
    return write_bag(root / "run", 2, BagSpec(seconds=2.0)), BAG_MAPPING


def _mcap(root: Path) -> tuple[Path, str]:
    return write_mcap(root / "bare.mcap", BagSpec(seconds=2.0)), BAG_MAPPING


SAMPLES: dict[str, Callable[[Path], tuple[Path, str]]] = {
    "csv": _csv,
    "parquet": _parquet,
    "rosbag": _rosbag,
    "mcap": _mcap,
}
"""A small log and its mapping for each built-in format."""


@pytest.mark.parametrize("name", reg.formats.names())
def test_every_installed_format_conforms(name: str, tmp_path: Path) -> None:
    cls = reg.formats.load(name)
    if name not in SAMPLES:
        check_format(cls)
        return
    log, mapping = SAMPLES[name](tmp_path)
    (tmp_path / "map.toml").write_text(mapping)
    check_format(cls, sample=log, mapping=tmp_path / "map.toml")


def test_the_built_ins_are_registered_through_entry_points() -> None:
    infos = {i.name: i for i in reg.formats.infos()}
    assert {"csv", "parquet", "rosbag", "mcap"} <= set(infos)
    assert {infos[n].source for n in SAMPLES} == {"entry-point"}
    assert infos["mcap"].target == "dadyn.importers.formats:McapFormat"


class _NoSuchMapping(CsvFormat):
    mapping_kind = "xlsx"  # type: ignore[assignment]


class _TwoWordArgument(CsvFormat):
    argument = "THE LOG"


class _NoHelp(CsvFormat):
    help = ""


class _ReturnsADict(CsvFormat):
    def read(self, path: Path, mapping: ImportMapping) -> SourceData:
        return {"time": []}  # type: ignore[return-value]


class _DropsAColumn(CsvFormat):
    def read(self, path: Path, mapping: ImportMapping) -> SourceData:
        data = super().read(path, mapping)
        data.signals = [s for s in data.signals if s.name != "gyro_x"]
        return data


class _ShiftsEachRead(CsvFormat):
    reads = 0

    def read(self, path: Path, mapping: ImportMapping) -> SourceData:
        data = super().read(path, mapping)
        type(self).reads += 1
        data.signals[0].values = data.signals[0].values + type(self).reads
        return data


class _NotAFormat(Plugin):
    name = "plain"
    mapping_kind = "tabular"
    help = "Import a plain log."
    argument = "INPUT"
    argument_help = "The log."

    def read(self, path: Path, mapping: ImportMapping) -> SourceData:
        return CsvFormat().read(path, mapping)


@pytest.mark.parametrize(
    ("cls", "message"),
    [
        (_NoSuchMapping, "mapping_kind must be one of tabular, rosbag, got 'xlsx'"),
        (_TwoWordArgument, "argument is the log's metavar, one word (INPUT), got 'THE LOG'"),
        (_NoHelp, "help must be a one-line string, got ''"),
        (_ReturnsADict, "read() must return a SourceData, got dict"),
        (_DropsAColumn, "one signal per mapped column: missing ['gyro_x'], not mapped []"),
        (_ShiftsEachRead, "signal 'roll' differs between two reads of"),
        (_NotAFormat, "does not derive from dadyn.importers.format.InputFormat"),
    ],
)
def test_a_broken_format_is_caught(cls: type, message: str, tmp_path: Path) -> None:
    log, mapping = _csv(tmp_path)
    (tmp_path / "map.toml").write_text(mapping)
    with pytest.raises(AssertionError, match=re.escape(message)):
        check_format(cls, sample=log, mapping=tmp_path / "map.toml")


JSONL_PLUGIN = '''
"""A third party's input format: a JSON-lines log, one object per time stamp."""

from pathlib import Path

from dadyn.importers.format import InputFormat


class JsonLinesFormat(InputFormat):
    name = "jsonl"
    mapping_kind = "tabular"
    help = "Import a JSON-lines log."
    argument = "LOG"
    argument_help = "A .jsonl file, one object per time stamp."

    def read(self, path: Path, mapping):
        import numpy as np
        import pandas as pd

        from dadyn.importers.checks import Place
        from dadyn.importers.signals import Signal, SourceData, constant_signals, kind_of
        from dadyn.importers.tabular import si_values
        from dadyn.importers.units import unit_factor

        frame = pd.read_json(path, lines=True, precise_float=True, dtype=False)
        source, rows = str(path), np.arange(len(frame))
        seconds = frame[mapping.time.column].to_numpy(float) * unit_factor("s", mapping.time.unit)
        t = seconds - seconds[0]
        timebase = Place(source, f"key {mapping.time.column!r}", "line")
        signals = [
            Signal(
                name, kind_of(name), t,
                si_values(name, spec, frame[spec.source].to_numpy(float)),
                spec.describe(), Place(source, f"key {spec.source!r}", "line"), timebase,
                rows, len(frame),
            )
            for name, spec in mapping.columns.items()
            if spec.source is not None
        ]
        signals += constant_signals(mapping, source, t, rows, len(frame), timebase)
        return SourceData(path, "jsonl", signals, len(frame), float(t[-1]), float(seconds[0]))
'''


def _jsonl_lab(root: Path) -> Path:
    frame = lab_log()
    frame.to_json(root / "lab.jsonl", orient="records", lines=True, double_precision=15)
    frame.to_csv(root / "lab.csv", index=False)
    (root / "map.toml").write_text(LAB_MAPPING)
    return root / "lab.jsonl"


def test_a_plugin_format_is_a_command_that_imports(fake_dist: FakeDist, tmp_path: Path) -> None:
    fake_dist(
        "dadyn-jsonl", {"dadyn.formats": {"jsonl": "dadyn_jsonl:JsonLinesFormat"}},
        {"dadyn_jsonl": JSONL_PLUGIN},
    )  # fmt: skip
    log = _jsonl_lab(tmp_path)
    check_format(reg.formats.load("jsonl"), sample=log, mapping=tmp_path / "map.toml")

    listing = runner.invoke(app, ["import", "--help"], env=ENV)
    assert "jsonl" in [ln.split()[1] for ln in listing.stdout.splitlines() if ln.startswith("│ ")]
    usage = runner.invoke(app, ["import", "jsonl", "--help"], env=ENV)
    assert usage.exit_code == 0 and "{LOG}" in usage.stdout and "JSON-lines log" in usage.stdout

    out = tmp_path / "out"
    res = runner.invoke(
        app,
        ["import", "jsonl", str(log), "--mapping", str(tmp_path / "map.toml"), "--out", str(out),
         "--split", "val"],
        env=ENV,
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    assert "lab: 2000 rows in, 1000 rows out at 50 Hz" in res.stdout
    report = json.loads((out / "lab.import.json").read_text())
    assert report["source_format"] == "jsonl"
    meta = json.loads((out / "lab.json").read_text())
    assert meta["provenance"]["importer"] == "dadyn.importers (jsonl)"
    reference = import_log("csv", tmp_path / "lab.csv", tmp_path / "map.toml", tmp_path / "csv")
    pd.testing.assert_frame_equal(
        pd.read_parquet(out / "lab.parquet"), reference.recording.table, rtol=1e-12
    )


def test_a_format_registered_in_memory_imports(tmp_path: Path) -> None:
    class Tsv(InputFormat):
        """Tab-separated values, read through the CSV reader of a converted copy."""

        name = "tsv-test"
        mapping_kind = "tabular"
        help = "Import a tab-separated log."

        def read(self, path: Path, mapping: ImportMapping) -> SourceData:
            copy = path.with_suffix(".csv")
            pd.read_csv(path, sep="\t").to_csv(copy, index=False)
            return CsvFormat().read(copy, mapping)

    lab_log().to_csv(tmp_path / "lab.tsv", sep="\t", index=False)
    (tmp_path / "map.toml").write_text(LAB_MAPPING)
    with reg.formats.registered(Tsv):
        result = import_log("tsv-test", tmp_path / "lab.tsv", tmp_path / "map.toml", tmp_path)
        assert "tsv-test" in reg.formats.names()
    assert "tsv-test" not in reg.formats.names()
    assert result.report.source_format == "csv"
    (tmp_path / "direct").mkdir()
    lab_log().to_csv(tmp_path / "direct" / "lab.csv", index=False)
    direct = tmp_path / "direct" / "lab.csv"
    reference = import_log("csv", direct, tmp_path / "map.toml", tmp_path / "direct")
    pd.testing.assert_frame_equal(result.recording.table, reference.recording.table)


def test_a_format_that_fails_to_load_breaks_no_other(fake_dist: FakeDist, tmp_path: Path) -> None:
    no_help = """
        from dadyn.importers.format import InputFormat

        class Silent(InputFormat):
            name = "silent"
            mapping_kind = "tabular"

            def read(self, path, mapping):
                raise NotImplementedError
    """
    fake_dist(
        "dadyn-broken",
        {"dadyn.formats": {"broken": "dadyn_broken_format:Nope", "silent": "dadyn_silent:Silent"}},
        {"dadyn_broken_format": "raise ImportError('no module named labsdk')\n",
         "dadyn_silent": no_help},
    )  # fmt: skip
    listing = runner.invoke(app, ["import", "--help"], env=ENV)
    assert listing.exit_code == 0, listing.output
    listed = [ln.split()[1] for ln in listing.stdout.splitlines() if ln.startswith("│ ")]
    assert {"broken", "silent", "csv", "rosbag"} <= set(listed)
    res = runner.invoke(app, ["import", "broken", "x.log", "--mapping", "m.toml"], env=ENV)
    assert res.exit_code == 1
    assert res.stderr.strip() == (
        "error: formats plugin 'broken' (dadyn_broken_format:Nope, from dadyn-broken) failed "
        "to import: ImportError: no module named labsdk"
    )
    res = runner.invoke(app, ["import", "silent", "x.log"], env=ENV)
    assert res.exit_code == 1
    assert res.stderr.startswith("error: formats plugin 'silent' is broken: ")
    assert "has no attribute 'help'" in res.stderr
    log = _jsonl_lab(tmp_path).with_suffix(".csv")
    ok = runner.invoke(
        app,
        ["import", "csv", str(log), "--mapping", str(tmp_path / "map.toml"), "--out",
         str(tmp_path / "out")],
        env=ENV,
    )  # fmt: skip
    assert ok.exit_code == 0, ok.output
