"""Reading and writing canonical recordings."""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pytest

from dadyn.data.io import (
    read_recording,
    read_recording_folder,
    read_sidecar,
    sidecar_path,
    write_recording,
)
from dadyn.data.recording import Recording
from dadyn.data.validate import RecordingError
from dadyn_ucat import UCAT_DESCRIPTOR

from .factory import canonical_recording

TRICKY = [0.1, 1 / 3, 1e-300, 5e-324, -0.0, 1e300, -2.5e-310, float(np.nextafter(1.0, 2.0))]


def tricky_recording(recording_id: str = "run1", **kwargs: object) -> Recording:
    rec = canonical_recording(recording_id, n_rows=200, **kwargs)  # type: ignore[arg-type]
    rng = np.random.default_rng(7)
    values = rng.normal(size=200) * 10.0 ** rng.integers(-30, 30, size=200)
    values[: len(TRICKY)] = TRICKY
    rec.table["pose_x"] = values
    rec.table["pressure"] = 1e5 + rng.normal(size=200) * 1e-9
    return rec


def assert_same_recording(back: Recording, rec: Recording) -> None:
    assert back.meta == rec.meta
    assert list(back.table.columns) == list(rec.table.columns)
    assert (back.table.dtypes == np.float64).all()
    pd.testing.assert_frame_equal(back.table, rec.table, check_exact=True)
    for name in rec.table.columns:
        a = rec.table[name].to_numpy()
        b = back.table[name].to_numpy()
        assert np.array_equal(a.view(np.uint64), b.view(np.uint64)) or (
            np.array_equal(np.isnan(a), np.isnan(b))
            and np.array_equal(a[~np.isnan(a)].view(np.uint64), b[~np.isnan(b)].view(np.uint64))
        ), name


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_round_trip_preserves_values_bit_for_bit_and_the_meta(tmp_path: Path, suffix: str) -> None:
    rec = tricky_recording()
    assert rec.table["vx"].isna().any()
    path = write_recording(rec, tmp_path / f"run1{suffix}")
    assert path == tmp_path / f"run1{suffix}"
    assert sorted(os.listdir(tmp_path)) == sorted([f"run1{suffix}", "run1.json"])
    assert_same_recording(read_recording(path, descriptor=UCAT_DESCRIPTOR), rec)


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_round_trip_per_fin_frequencies(tmp_path: Path, suffix: str) -> None:
    rec = canonical_recording(n_fins=2, per_fin_freq=True, labels=False, poses=False)
    path = write_recording(rec, tmp_path / f"r{suffix}")
    assert_same_recording(read_recording(path), rec)


def test_sidecar_is_readable_json_of_the_meta(tmp_path: Path) -> None:
    rec = canonical_recording()
    write_recording(rec, tmp_path / "r.csv")
    data = json.loads((tmp_path / "r.json").read_text(encoding="utf-8"))
    assert data == rec.meta.model_dump(mode="json")
    assert read_sidecar(tmp_path / "r.json") == rec.meta


def test_sidecar_path() -> None:
    assert sidecar_path("d/run.parquet") == Path("d/run.json")


def test_write_creates_missing_folders(tmp_path: Path) -> None:
    path = write_recording(canonical_recording(), tmp_path / "a" / "b" / "r.parquet")
    assert path.is_file()
    assert (tmp_path / "a" / "b" / "r.json").is_file()


def test_write_refuses_an_existing_table(tmp_path: Path) -> None:
    table = tmp_path / "r.csv"
    table.write_text("keep")
    with pytest.raises(
        FileExistsError, match=re.escape(f"{table} already exists; pass --force to overwrite")
    ):
        write_recording(canonical_recording(), table)
    assert table.read_text() == "keep"
    assert os.listdir(tmp_path) == ["r.csv"]


def test_write_refuses_an_existing_sidecar_before_writing_the_table(tmp_path: Path) -> None:
    sidecar = tmp_path / "r.json"
    sidecar.write_text("keep")
    with pytest.raises(
        FileExistsError, match=re.escape(f"{sidecar} already exists; pass --force to overwrite")
    ):
        write_recording(canonical_recording(), tmp_path / "r.parquet")
    assert sidecar.read_text() == "keep"
    assert os.listdir(tmp_path) == ["r.json"]


def test_write_names_both_existing_files(tmp_path: Path) -> None:
    rec = canonical_recording()
    path = write_recording(rec, tmp_path / "r.csv")
    with pytest.raises(
        FileExistsError,
        match=re.escape(
            f"{path} and {tmp_path / 'r.json'} already exist; pass --force to overwrite"
        ),
    ):
        write_recording(rec, path)


def test_force_overwrites_both_files(tmp_path: Path) -> None:
    path = write_recording(canonical_recording(seed=1), tmp_path / "r.csv")
    newer = canonical_recording("run2", seed=2)
    write_recording(newer, path, force=True)
    assert_same_recording(read_recording(path), newer)
    assert sorted(os.listdir(tmp_path)) == ["r.csv", "r.json"]


def test_write_refuses_a_non_canonical_recording(tmp_path: Path) -> None:
    rec = canonical_recording()
    rec.table.loc[3, "gyro_y"] = np.nan
    path = tmp_path / "r.csv"
    with pytest.raises(
        RecordingError,
        match=re.escape(
            f"{path}: column 'gyro_y', row 3: nan in a sensor column (the only non-finite row)"
        ),
    ):
        write_recording(rec, path)
    assert os.listdir(tmp_path) == []
    write_recording(rec, path, validate=False)
    assert read_recording(path, validate=False).table["gyro_y"].isna().sum() == 1


def test_a_failing_writer_leaves_nothing_behind(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def broken(self: pd.DataFrame, path: Path, **kwargs: object) -> None:
        Path(path).write_bytes(b"PAR1 half")
        raise OSError("disk full")

    monkeypatch.setattr(pd.DataFrame, "to_parquet", broken)
    with pytest.raises(OSError, match="disk full"):
        write_recording(canonical_recording(), tmp_path / "r.parquet")
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("func", ["read", "write"])
def test_unsupported_suffix(tmp_path: Path, func: str) -> None:
    path = tmp_path / "r.txt"
    message = f"{path}: unsupported table format '.txt' (expected .csv or .parquet)"
    with pytest.raises(RecordingError, match=re.escape(message)):
        if func == "read":
            read_recording(path)
        else:
            write_recording(canonical_recording(), path)


def test_missing_sidecar(tmp_path: Path) -> None:
    path = write_recording(canonical_recording(), tmp_path / "r.csv")
    (tmp_path / "r.json").unlink()
    with pytest.raises(RecordingError) as info:
        read_recording(path)
    assert str(info.value) == (
        f"{tmp_path / 'r.json'}: sidecar is missing (every table needs <stem>.json)"
    )


def test_missing_table_and_sidecar_are_both_reported(tmp_path: Path) -> None:
    with pytest.raises(RecordingError) as info:
        read_recording(tmp_path / "r.parquet")
    assert str(info.value) == (
        f"{tmp_path / 'r.parquet'}: file not found\n"
        f"{tmp_path / 'r.json'}: sidecar is missing (every table needs <stem>.json)"
    )


def write_sidecar(tmp_path: Path, text: str) -> Path:
    path = write_recording(canonical_recording(), tmp_path / "r.csv")
    (tmp_path / "r.json").write_text(text, encoding="utf-8")
    return path


def test_malformed_sidecar_json(tmp_path: Path) -> None:
    path = write_sidecar(tmp_path, '{"robot": ')
    with pytest.raises(RecordingError) as info:
        read_recording(path)
    assert str(info.value) == (
        f"{tmp_path / 'r.json'}: cannot read the sidecar: "
        "JSONDecodeError: Expecting value: line 1 column 11 (char 10)"
    )
    assert isinstance(info.value.__cause__, json.JSONDecodeError)


@pytest.mark.parametrize(
    ("text", "kind"),
    [("[1, 2]", "an array"), ("null", "null"), ('"x"', "a string"), ("3.5", "a number")],
)
def test_sidecar_that_is_not_an_object(tmp_path: Path, text: str, kind: str) -> None:
    path = write_sidecar(tmp_path, text)
    with pytest.raises(RecordingError) as info:
        read_recording(path)
    assert str(info.value) == f"{tmp_path / 'r.json'}: sidecar must be a JSON object, got {kind}"


def test_infinite_sample_rate_in_the_sidecar(tmp_path: Path) -> None:
    text = json.dumps({"robot": "ucat", "recording_id": "r", "sample_rate": float("inf")})
    assert "Infinity" in text
    path = write_sidecar(tmp_path, text)
    with pytest.raises(RecordingError) as info:
        read_recording(path, descriptor=UCAT_DESCRIPTOR)
    assert str(info.value) == (
        f"{tmp_path / 'r.json'}: field 'sample_rate': Input should be a finite number (got inf)"
    )


def test_long_invalid_values_are_shortened(tmp_path: Path) -> None:
    text = json.dumps({"robot": "ucat", "recording_id": "r", "sample_rate": "x" * 200})
    path = write_sidecar(tmp_path, text)
    with pytest.raises(RecordingError) as info:
        read_recording(path)
    shown = repr("x" * 200)[:57] + "..."
    assert str(info.value) == (
        f"{tmp_path / 'r.json'}: field 'sample_rate': Input should be a valid number (got {shown})"
    )


def refusal(path: Path) -> str:
    """The message of the error that reading ``path`` raises."""
    with pytest.raises(RecordingError) as info:
        read_recording(path)
    return str(info.value)


@pytest.mark.parametrize(("value", "shown"), [(True, "True"), ("50", "'50'"), ("5e1", "'5e1'")])
def test_a_sample_rate_that_is_not_a_json_number_is_refused(
    tmp_path: Path, value: object, shown: str
) -> None:
    """Found by tests/data/test_fuzz.py: ``true`` was read as 1 Hz and ``"50"`` as 50 Hz."""
    text = json.dumps({"robot": "ucat", "recording_id": "r", "sample_rate": value})
    path = write_sidecar(tmp_path, text)
    assert refusal(path) == (
        f"{tmp_path / 'r.json'}: field 'sample_rate': Input should be a valid number (got {shown})"
    )


def test_a_sidecar_key_given_twice_is_refused(tmp_path: Path) -> None:
    """Found by tests/data/test_fuzz.py: ``json`` kept the last of two values silently."""
    text = '{"robot": "ucat", "recording_id": "r", "sample_rate": 50.0, "sample_rate": 10.0}'
    path = write_sidecar(tmp_path, text)
    assert refusal(path) == (
        f"{tmp_path / 'r.json'}: field 'sample_rate': appears twice; give each field once"
    )
    nested = (
        '{"robot": "ucat", "recording_id": "r", "sample_rate": 50, "provenance": {"a": 1, "a": 2}}'
    )
    (tmp_path / "r.json").write_text(nested, encoding="utf-8")
    with pytest.raises(RecordingError, match=r"r\.json: field 'a': appears twice"):
        read_recording(path)


def test_an_empty_robot_name_is_refused(tmp_path: Path) -> None:
    path = write_sidecar(tmp_path, '{"robot": "", "recording_id": "r", "sample_rate": 50}')
    assert refusal(path) == (
        f"{tmp_path / 'r.json'}: field 'robot': String should have at least 1 character (got '')"
    )


def test_a_csv_with_only_a_header_says_no_rows_once(tmp_path: Path) -> None:
    """Found by tests/data/test_fuzz.py: every column of the empty table (object dtype once
    read) was also reported as 'dtype is object, not numeric'."""
    rec = canonical_recording()
    path = write_recording(rec, tmp_path / "r.csv")
    path.write_text(path.read_text().splitlines()[0] + "\n")
    assert refusal(path) == f"{path}: the table has no rows"


def test_the_index_a_parquet_file_stores_is_a_column_or_dropped(tmp_path: Path) -> None:
    """Found by tests/data/test_fuzz.py: a stored index ('frame') vanished from the columns,
    and a sliced frame's index came back as RangeIndex(10, 60), not 0..n."""
    rec = canonical_recording()
    path = write_recording(rec, tmp_path / "r.parquet")
    rec.table.set_axis(pd.RangeIndex(10, 60), axis=0).to_parquet(path)
    back = read_recording(path).table
    assert back.index.equals(pd.RangeIndex(50))
    pd.testing.assert_frame_equal(back, rec.table, check_exact=True)
    rec.table.set_axis(pd.RangeIndex(50, name="frame"), axis=0).to_parquet(path)
    assert refusal(path) == f"{path}: column 'frame': unknown column"
    rec.table.set_index("time").to_parquet(path)
    back = read_recording(path).table
    assert list(back.columns) == list(rec.table.columns)
    pd.testing.assert_frame_equal(back, rec.table, check_exact=True)


def _csv_lines(tmp_path: Path) -> tuple[Path, list[str]]:
    path = write_recording(canonical_recording(n_rows=20), tmp_path / "r.csv")
    return path, path.read_text().splitlines()


def test_a_trailing_comma_on_every_line_is_refused_not_shifted(tmp_path: Path) -> None:
    """Found by tests/data/test_fuzz.py: ``read_csv`` took the first column for the index and
    shifted every value one column to the left."""
    path, lines = _csv_lines(tmp_path)
    n = lines[0].count(",") + 1
    path.write_text("\n".join([lines[0], *(line + "," for line in lines[1:])]) + "\n")
    assert refusal(path) == (
        f"{path}: lines 2, 3, 4, 5, 6 and 15 more: more fields than the header's {n}: a "
        "separator too many (a trailing comma?) or a column without a name; the values after "
        "it would be shifted"
    )


@pytest.mark.parametrize("where", ["mid-file", "at the end"])
def test_a_line_cut_short_is_refused_not_nan_filled(tmp_path: Path, where: str) -> None:
    """Found by tests/data/test_fuzz.py: the missing fields of a line cut short mid-file
    became NaN labels; a file cut mid-line failed on a NaN that named no line."""
    path, lines = _csv_lines(tmp_path)
    n = lines[0].count(",") + 1
    k = 5 if where == "mid-file" else len(lines) - 1
    lines[k] = lines[k].rsplit(",", 2)[0]
    path.write_text("\n".join(lines) + ("\n" if where == "mid-file" else ""))
    assert refusal(path) == (
        f"{path}: line {k + 1}: fewer fields than the header's {n} ({n - 2}): the line is cut "
        "short (a truncated file?); its missing values cannot be told from NaN"
    )


def test_csv_column_names_are_read_as_written(tmp_path: Path) -> None:
    """Found by tests/data/test_fuzz.py: ``read_csv`` renamed a repeated column 'gyro_x.1' and
    an empty one 'Unnamed: 12', so the messages named columns that the file does not have."""
    path, lines = _csv_lines(tmp_path)
    header = lines[0].split(",")
    header[header.index("gyro_y")] = "gyro_x"
    header[header.index("acc_x")] = ""
    path.write_text("\n".join([",".join(header), *lines[1:]]) + "\n")
    assert refusal(path).splitlines() == [
        f"{path}: column 'gyro_x': appears 2 times; each column must appear once",
        f"{path}: column '': unknown column",
        f"{path}: column 'gyro_y': required column is missing",
        f"{path}: column 'acc_x': required column is missing",
    ]
    assert list(read_recording(path, validate=False).table.columns) == header


def test_invalid_sidecar_fields_are_each_named(tmp_path: Path) -> None:
    text = json.dumps({"robot": "ucat", "sample_rate": -1, "split": "dev", "colour": "red"})
    path = write_sidecar(tmp_path, text)
    with pytest.raises(RecordingError) as info:
        read_recording(path)
    side = tmp_path / "r.json"
    assert str(info.value).splitlines() == [
        f"{side}: field 'recording_id': Field required",
        f"{side}: field 'sample_rate': Input should be greater than 0 (got -1)",
        f"{side}: field 'split': Input should be 'train', 'val' or 'test' (got 'dev')",
        f"{side}: field 'colour': Extra inputs are not permitted (got 'red')",
    ]


def test_truncated_parquet_names_the_file_and_chains_the_cause(tmp_path: Path) -> None:
    path = write_recording(canonical_recording(), tmp_path / "r.parquet")
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(RecordingError) as info:
        read_recording(path)
    cause = info.value.__cause__
    assert isinstance(cause, pa.ArrowException)
    first_line = str(cause).strip().splitlines()[0]
    assert str(info.value) == (
        f"{path}: cannot read the parquet table: {type(cause).__name__}: {first_line}"
    )


@pytest.mark.parametrize(
    ("content", "detail"),
    [
        ("", "EmptyDataError: No columns to parse from file"),
        (
            "time,pressure\n0.0,1.0\n0.02,1.0,7.0\n",
            "ParserError: Error tokenizing data. C error: Expected 2 fields in line 3, saw 3",
        ),
    ],
)
def test_corrupt_csv_names_the_file_and_chains_the_cause(
    tmp_path: Path, content: str, detail: str
) -> None:
    path = write_recording(canonical_recording(), tmp_path / "r.csv")
    path.write_text(content)
    with pytest.raises(RecordingError) as info:
        read_recording(path)
    assert str(info.value) == f"{path}: cannot read the csv table: {detail}"
    assert isinstance(info.value.__cause__, pd.errors.ParserError | pd.errors.EmptyDataError)


def test_descriptor_checks_fin_count_and_sample_rate(tmp_path: Path) -> None:
    path = write_recording(canonical_recording(n_fins=3, sample_rate=100.0), tmp_path / "r.csv")
    assert read_recording(path).table.shape[0] == 50
    with pytest.raises(RecordingError) as info:
        read_recording(path, descriptor=UCAT_DESCRIPTOR)
    assert str(info.value) == (
        f"{path}: has 3 fins (fin1..fin3), robot 'ucat' has 4\n"
        f"{tmp_path / 'r.json'}: field 'sample_rate' is 100 Hz, robot 'ucat' records at 50 Hz"
    )


def test_table_rate_is_checked_against_the_sidecar(tmp_path: Path) -> None:
    rec = canonical_recording(sample_rate=50.0)
    rec = Recording(meta=rec.meta.model_copy(update={"sample_rate": 25.0}), table=rec.table)
    path = write_recording(rec, tmp_path / "r.parquet", validate=False)
    with pytest.raises(RecordingError) as info:
        read_recording(path)
    assert str(info.value) == (
        f"{path}: column 'time': median time step 0.02 s (50 Hz) does not match the sample "
        "rate 25 Hz (tolerance 1 %)"
    )
    assert read_recording(path, validate=False).meta.sample_rate == 25.0


def test_unknown_columns_survive_a_read_without_validation(tmp_path: Path) -> None:
    rec = canonical_recording()
    rec.table["note"] = 1.0
    path = write_recording(rec, tmp_path / "r.csv", validate=False)
    with pytest.raises(RecordingError, match=re.escape(f"{path}: column 'note': unknown column")):
        read_recording(path)
    assert "note" in read_recording(path, validate=False).table.columns


def test_folder_is_read_sorted_by_recording_id(tmp_path: Path) -> None:
    recs = {
        "a.parquet": canonical_recording("zeta", seed=1),
        "b.csv": canonical_recording("alpha", seed=2),
        "c.csv": canonical_recording("mid", seed=3),
    }
    for name, rec in recs.items():
        write_recording(rec, tmp_path / name)
    (tmp_path / ".hidden.csv").write_text("not a recording")
    (tmp_path / "notes.txt").write_text("ignored")
    (tmp_path / "sub").mkdir()
    write_recording(canonical_recording("nested"), tmp_path / "sub" / "n.csv")
    got = read_recording_folder(tmp_path, descriptor=UCAT_DESCRIPTOR)
    assert [r.recording_id for r in got] == ["alpha", "mid", "zeta"]
    for rec in got:
        original = next(r for r in recs.values() if r.recording_id == rec.recording_id)
        assert_same_recording(rec, original)


def test_empty_folder_is_an_error(tmp_path: Path) -> None:
    (tmp_path / "x.json").write_text("{}")
    with pytest.raises(RecordingError) as info:
        read_recording_folder(tmp_path)
    assert str(info.value) == f"{tmp_path}: no recordings (no .csv or .parquet tables)"


def test_missing_folder_and_file_instead_of_folder(tmp_path: Path) -> None:
    with pytest.raises(RecordingError) as info:
        read_recording_folder(tmp_path / "nope")
    assert str(info.value) == f"{tmp_path / 'nope'}: folder not found"
    (tmp_path / "f").write_text("")
    with pytest.raises(RecordingError) as info:
        read_recording_folder(tmp_path / "f")
    assert str(info.value) == f"{tmp_path / 'f'}: is not a folder"


def test_folder_reports_every_bad_file_and_skips_none(tmp_path: Path) -> None:
    write_recording(canonical_recording("good"), tmp_path / "good.csv")
    (tmp_path / "orphan.csv").write_text("time\n0.0\n")
    bad = canonical_recording("bad", n_fins=3)
    write_recording(bad, tmp_path / "bad.parquet")
    with pytest.raises(RecordingError) as info:
        read_recording_folder(tmp_path, descriptor=UCAT_DESCRIPTOR)
    assert str(info.value).splitlines() == [
        f"{tmp_path / 'bad.parquet'}: has 3 fins (fin1..fin3), robot 'ucat' has 4",
        f"{tmp_path / 'orphan.json'}: sidecar is missing (every table needs <stem>.json)",
    ]


def test_two_tables_sharing_a_sidecar(tmp_path: Path) -> None:
    write_recording(canonical_recording("r"), tmp_path / "r.csv")
    canonical_recording("r").table.to_parquet(tmp_path / "r.parquet", index=False)
    with pytest.raises(RecordingError) as info:
        read_recording_folder(tmp_path)
    assert str(info.value) == (
        f"{tmp_path / 'r.json'}: sidecar is shared by r.csv and r.parquet; "
        "keep one table per recording"
    )


def test_duplicate_recording_ids(tmp_path: Path) -> None:
    write_recording(canonical_recording("same", seed=1), tmp_path / "a.csv")
    write_recording(canonical_recording("same", seed=2), tmp_path / "b.parquet")
    with pytest.raises(RecordingError) as info:
        read_recording_folder(tmp_path)
    assert str(info.value) == f"{tmp_path}: recording id 'same' is used by a.csv and b.parquet"


def test_clean_and_true_columns_cut_short_are_refused_and_empty_fields_are_nan(
    tmp_path: Path,
) -> None:
    """Diagnostic columns written as the last ones in a CSV: empty fields (a NaN burst) read
    as NaN like the labels' do, and a line whose clean_* values are missing is refused, not
    NaN-filled."""
    rec = canonical_recording(n_rows=20)
    for c in ("true_vx", "true_vy", "true_wz", "clean_vx", "clean_vy", "clean_wz"):
        rec.table[c] = 0.1
    rec.table.loc[4:9, ["clean_vx", "clean_vy", "clean_wz"]] = np.nan
    path = write_recording(rec, tmp_path / "r.csv")
    back = read_recording(path).table
    assert back["clean_vx"].isna().to_numpy().nonzero()[0].tolist() == list(range(4, 10))
    pd.testing.assert_frame_equal(back, rec.table, check_exact=True)

    lines = path.read_text().splitlines()
    assert lines[0].endswith("true_wz,clean_vx,clean_vy,clean_wz")
    n = lines[0].count(",") + 1
    lines[12] = lines[12].rsplit(",", 3)[0]
    path.write_text("\n".join(lines) + "\n")
    assert refusal(path) == (
        f"{path}: line 13: fewer fields than the header's {n} ({n - 3}): the line is cut "
        "short (a truncated file?); its missing values cannot be told from NaN"
    )
