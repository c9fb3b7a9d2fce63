"""Every failed file operation names its path and a fix: a full disk, a folder or a FIFO given
as a recording (issue 25 item 7)."""

from __future__ import annotations

import errno
import os
from pathlib import Path

import pytest
from typer.testing import CliRunner

from dadyn.atomic import atomic_write_bytes, atomic_write_text, file_problem
from dadyn.cli import app
from dadyn.cli.errors import os_error_message
from dadyn.data.io import read_recording, read_sidecar, write_recording
from dadyn.data.validate import RecordingError
from tests.data.factory import canonical_recording
from tests.importers.factory import LAB_MAPPING, lab_log

runner = CliRunner()

FULL = "No space left on device; the disk is full; free some space or use another disk"


def _disk_full(self: Path, data: bytes) -> int:
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def test_a_full_disk_names_the_output_and_leaves_nothing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(Path, "write_bytes", _disk_full)
    target = tmp_path / "results.json"
    with pytest.raises(OSError) as info:
        atomic_write_text(target, "{}")
    assert info.value.errno == errno.ENOSPC and info.value.filename == str(target)
    assert os_error_message(info.value) == f"{target}: {FULL}"
    assert list(tmp_path.iterdir()) == []


def test_a_full_disk_in_a_command_is_one_line_naming_the_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    lab_log().to_csv(tmp_path / "lab.csv", index=False)
    (tmp_path / "map.toml").write_text(LAB_MAPPING)
    monkeypatch.setattr(Path, "write_bytes", _disk_full)
    out = tmp_path / "out"
    args = ["import", "csv", str(tmp_path / "lab.csv"), "--mapping", str(tmp_path / "map.toml")]
    res = runner.invoke(app, [*args, "--out", str(out)])
    assert res.exit_code == 1
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: {out}{os.sep}")
    assert lines[0].endswith(FULL)


def test_an_error_without_a_path_still_gets_its_fix() -> None:
    exc = OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    assert os_error_message(exc) == f"[Errno 28] {FULL}"


def test_an_existing_target_keeps_its_own_message(tmp_path: Path) -> None:
    atomic_write_bytes(tmp_path / "a", b"1")
    with pytest.raises(FileExistsError) as info:
        atomic_write_bytes(tmp_path / "a", b"2")
    assert str(info.value) == f"{tmp_path / 'a'} already exists; pass --force to overwrite"


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs on this platform")
def test_a_fifo_or_a_folder_given_as_a_recording_says_what_it_is(tmp_path: Path) -> None:
    rec = canonical_recording("r1", n_rows=20)
    write_recording(rec, tmp_path / "r1.csv")
    os.mkfifo(tmp_path / "pipe.csv")
    (tmp_path / "pipe.json").write_bytes((tmp_path / "r1.json").read_bytes())
    with pytest.raises(RecordingError) as info:
        read_recording(tmp_path / "pipe.csv")
    assert str(info.value) == (
        f"{tmp_path / 'pipe.csv'}: is not a regular file (a pipe, socket or device); give the "
        "recording's table as a file"
    )
    (tmp_path / "folder.csv").mkdir()
    (tmp_path / "folder.json").write_bytes((tmp_path / "r1.json").read_bytes())
    with pytest.raises(RecordingError, match=r"folder.csv: is a directory, not a file; give the"):
        read_recording(tmp_path / "folder.csv")
    (tmp_path / "side.json").mkdir()
    with pytest.raises(RecordingError, match=r"side.json: is a directory, not a file"):
        read_sidecar(tmp_path / "side.json")
    with pytest.raises(RecordingError, match=r"gone.csv: file not found"):
        read_recording(tmp_path / "gone.csv")


def test_file_problem_sees_unreadable_files(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "a.csv"
    path.write_text("x")
    assert file_problem(path) is None
    monkeypatch.setattr(os, "access", lambda p, mode: False)
    assert file_problem(path) == "cannot be read (Permission denied); check its permissions"


def test_a_folder_that_cannot_be_written_names_the_output(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def refused(*args: object, **kwargs: object) -> tuple[int, str]:
        hidden = str(tmp_path / ".results.abc.tmp.json")
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), hidden)

    monkeypatch.setattr("tempfile.mkstemp", refused)
    target = tmp_path / "results.json"
    with pytest.raises(PermissionError) as info:
        atomic_write_text(target, "{}")
    assert os_error_message(info.value) == (
        f"{target}: Permission denied; check its permissions, or use another path"
    )
