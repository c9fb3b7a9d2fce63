"""Atomic writes: all or nothing, and no overwriting without force."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pandas as pd
import pytest

from dadyn.atomic import atomic_path, atomic_write_bytes, atomic_write_text, exists_error


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def test_write_text_creates_the_file_and_leaves_no_temporary(tmp_path: Path) -> None:
    target = tmp_path / "a.json"
    assert atomic_write_text(target, '{"x": 1}\n') == target
    assert target.read_text(encoding="utf-8") == '{"x": 1}\n'
    assert os.listdir(tmp_path) == ["a.json"]


def test_write_bytes_round_trips(tmp_path: Path) -> None:
    data = bytes(range(256)) * 3
    target = atomic_write_bytes(tmp_path / "blob.bin", data)
    assert target.read_bytes() == data


def test_existing_target_is_refused_without_force(tmp_path: Path) -> None:
    target = tmp_path / "a.txt"
    target.write_text("old")
    with pytest.raises(
        FileExistsError, match=re.escape(f"{target} already exists; pass --force to overwrite")
    ):
        atomic_write_text(target, "new")
    assert target.read_text() == "old"
    assert os.listdir(tmp_path) == ["a.txt"]


def test_force_replaces_and_keeps_the_file_mode(tmp_path: Path) -> None:
    target = tmp_path / "a.txt"
    target.write_text("old")
    target.chmod(0o640)
    atomic_write_text(target, "new", force=True)
    assert target.read_text() == "new"
    assert target.stat().st_mode & 0o777 == 0o640


def test_new_file_gets_the_umask_mode_not_the_private_temp_mode(tmp_path: Path) -> None:
    target = atomic_write_text(tmp_path / "a.txt", "x")
    assert target.stat().st_mode & 0o777 == 0o666 & ~_umask()


def test_atomic_path_yields_a_hidden_sibling_with_the_same_suffix(tmp_path: Path) -> None:
    target = tmp_path / "rec.parquet"
    with atomic_path(target) as tmp:
        assert tmp.parent == tmp_path
        assert tmp.name.startswith(".rec.")
        assert tmp.suffix == ".parquet"
        assert not target.exists()
        pd.DataFrame({"a": [1.5, 2.5]}).to_parquet(tmp, index=False)
    assert pd.read_parquet(target)["a"].tolist() == [1.5, 2.5]
    assert os.listdir(tmp_path) == ["rec.parquet"]


def test_atomic_path_deletes_the_temporary_on_error_and_keeps_the_old_file(
    tmp_path: Path,
) -> None:
    target = tmp_path / "a.csv"
    target.write_text("old")
    with pytest.raises(RuntimeError, match="writer failed"), atomic_path(target, force=True) as tmp:
        tmp.write_text("half")
        raise RuntimeError("writer failed")
    assert target.read_text() == "old"
    assert os.listdir(tmp_path) == ["a.csv"]


def test_atomic_path_on_error_creates_nothing(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="boom"), atomic_path(tmp_path / "a.csv"):
        raise ValueError("boom")
    assert os.listdir(tmp_path) == []


def test_a_target_that_appears_during_the_write_is_not_clobbered(tmp_path: Path) -> None:
    target = tmp_path / "a.txt"
    with (
        pytest.raises(
            FileExistsError, match=re.escape(f"{target} already exists; pass --force to overwrite")
        ),
        atomic_path(target) as tmp,
    ):
        tmp.write_text("mine")
        target.write_text("theirs")
    assert target.read_text() == "theirs"
    assert os.listdir(tmp_path) == ["a.txt"]


def test_missing_directory_is_named(tmp_path: Path) -> None:
    target = tmp_path / "no" / "a.txt"
    with pytest.raises(
        FileNotFoundError,
        match=re.escape(f"directory {target.parent} does not exist (writing {target})"),
    ):
        atomic_write_text(target, "x")


def test_a_writer_that_removes_the_temporary_is_an_error(tmp_path: Path) -> None:
    target = tmp_path / "a.txt"
    with (
        pytest.raises(FileNotFoundError, match="the writer removed the temporary file"),
        atomic_path(target) as tmp,
    ):
        tmp.unlink()
    assert not target.exists()


def test_exists_error_names_every_path() -> None:
    assert str(exists_error("a.csv")) == "a.csv already exists; pass --force to overwrite"
    assert (
        str(exists_error("a.csv", "a.json"))
        == "a.csv and a.json already exist; pass --force to overwrite"
    )
    assert str(exists_error("a", "b", "c")) == "a, b and c already exist; pass --force to overwrite"
    with pytest.raises(ValueError, match=re.escape("exists_error needs at least one path")):
        exists_error()
