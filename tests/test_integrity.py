"""The completion marker vouches for each file by SHA-256: any edit, removal or older marker
makes the folder unfinished, named in words; re-rendered files are listed, not hashed."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest

from dadyn.integrity import COMPLETE_FILE, marker_problem, sha256_file, write_marker


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    out = tmp_path / "cell"
    (out / "plots").mkdir(parents=True)
    (out / "results.csv").write_text("model,rmse_vx\na,0.25\n")
    (out / "weights.pt").write_bytes(bytes(range(256)) * 4000)
    (out / "plots" / "a.png").write_bytes(b"png")
    (out / ".hidden.tmp").write_text("a temporary file")
    write_marker(out, unhashed=["plots"])
    return out


def test_the_marker_lists_every_file_and_hashes_all_but_the_unhashed(folder: Path) -> None:
    marker = json.loads((folder / COMPLETE_FILE).read_text())
    assert marker["files"] == ["plots/a.png", "results.csv", "weights.pt"]
    assert marker["sha256"] == {
        name: hashlib.sha256((folder / name).read_bytes()).hexdigest()
        for name in ("results.csv", "weights.pt")
    }
    assert sha256_file(folder / "weights.pt") == marker["sha256"]["weights.pt"]
    assert marker_problem(folder, ["results.csv"]) is None


def test_a_redrawn_plot_leaves_the_folder_complete(folder: Path) -> None:
    (folder / "plots" / "a.png").write_bytes(b"drawn again")
    assert marker_problem(folder) is None


@pytest.mark.parametrize(
    ("damage", "problem"),
    [
        (lambda f: (f / "results.csv").write_text("model,rmse_vx\na,0.24\n"),
         "{f}/results.csv changed since it was written"),
        (lambda f: (f / "weights.pt").unlink(), "{f}/weights.pt is missing"),
        (lambda f: (f / COMPLETE_FILE).unlink(), f"{{f}} has no {COMPLETE_FILE}"),
        (lambda f: (f / COMPLETE_FILE).write_text('{"files": ["results.csv"]}'),
         f"{{f}}/{COMPLETE_FILE} holds no hashes (written by an older dadyn)"),
        (lambda f: (f / COMPLETE_FILE).write_text("[1, 2"),
         f"{{f}}/{COMPLETE_FILE} cannot be read"),
        (lambda f: (f / COMPLETE_FILE).write_text("[]"), f"{{f}}/{COMPLETE_FILE} cannot be read"),
    ],
)  # fmt: skip
def test_a_damaged_folder_is_named_unfinished(folder: Path, damage, problem: str) -> None:
    damage(folder)
    assert marker_problem(folder) == problem.format(f=folder)


def test_a_required_file_the_marker_does_not_vouch_for(folder: Path) -> None:
    assert marker_problem(folder, ["results.csv", "selection_inputs.npz"]) == (
        f"{folder / COMPLETE_FILE} does not vouch for selection_inputs.npz"
    )
    assert marker_problem(folder.parent / "gone") == f"{folder.parent / 'gone'} is missing"
