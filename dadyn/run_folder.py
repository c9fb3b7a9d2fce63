"""The layout of a run folder: every file name in it, and whether it holds a finished run.

A run folder (``dadyn run``'s, each cell of ``dadyn compare``) and a curve cell's folder are
laid out by :class:`RunFolder`, the one place that names their files: every module that
writes or reads one asks it for the path (``RunFolder(out).results_csv``) or the name
(``RunFolder.RESULTS_CSV``), and for the lists of what a run writes, what a report needs and
what is rendered. Whether a folder is finished is said here too: :meth:`RunFolder.is_complete`
(its completion marker is there) and :meth:`RunFolder.problem` (the marker is there and every
file it vouches for, the required ones among them, is unchanged since it was written:
:func:`dadyn.integrity.marker_problem`).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

from dadyn.integrity import COMPLETE_FILE, marker_problem

__all__ = ["RunFolder"]


@dataclass(frozen=True)
class RunFolder:
    """One run folder (or curve cell folder) at ``path``: the paths of its files.

    The class attributes are the file names, the properties their paths in this folder.
    """

    path: Path

    RESULTS_JSON: ClassVar[str] = "results.json"
    RESULTS_CSV: ClassVar[str] = "results.csv"
    PER_RECORDING_CSV: ClassVar[str] = "results_per_recording.csv"
    RESULTS_MD: ClassVar[str] = "results.md"
    WEIGHTS: ClassVar[str] = "weights.pt"
    PREDICTIONS: ClassVar[str] = "predictions.npz"
    EMBEDDINGS: ClassVar[str] = "embeddings.npz"
    MANIFEST: ClassVar[str] = "manifest.json"
    TRACKS: ClassVar[str] = "tracks.npz"
    """The target test recordings' tracks (:mod:`dadyn.report.saved`); optional on reading."""
    PLOTS: ClassVar[str] = "plots"
    REPORT_MD: ClassVar[str] = "report.md"
    REPORT_HTML: ClassVar[str] = "report.html"
    DEAD_RECKONING: ClassVar[str] = "dead_reckoning.json"
    CHECKPOINTS: ClassVar[str] = "checkpoints"
    """The per-epoch training checkpoints (:mod:`dadyn.checkpoint`), removed when it ends."""
    SELECTION_INPUTS: ClassVar[str] = "selection_inputs.npz"
    """What a compare cell keeps for the label-free selection scores."""
    TRACEBACK: ClassVar[str] = "traceback.txt"
    """A failed compare cell's traceback (removed when the cell next succeeds)."""
    BUDGET: ClassVar[str] = "budget.json"
    """A curve cell's label budget and skipped rows."""
    CONFIG: ClassVar[str] = "config.json"
    """The resolved config a curve cell ran under."""
    COMPLETE: ClassVar[str] = COMPLETE_FILE
    """The completion marker, written last (its content: :mod:`dadyn.integrity`)."""

    RESULT_FILES: ClassVar[tuple[str, ...]] = (
        RESULTS_JSON,
        RESULTS_CSV,
        PER_RECORDING_CSV,
        RESULTS_MD,
        WEIGHTS,
        PREDICTIONS,
        EMBEDDINGS,
        MANIFEST,
    )
    """What :func:`~dadyn.report.run_folder.write_run` writes besides the tracks, in order."""
    REQUIRED_FILES: ClassVar[tuple[str, ...]] = (
        RESULTS_JSON,
        RESULTS_CSV,
        PREDICTIONS,
        EMBEDDINGS,
        MANIFEST,
    )
    """The files a report is rendered from (``weights.pt`` is not needed)."""
    RENDERED: ClassVar[tuple[str, ...]] = (PLOTS, REPORT_MD, REPORT_HTML, DEAD_RECKONING)
    """What the report renders from the other files (and ``dadyn report`` renders again):
    listed in the completion marker, not hashed."""
    CURVE_CELL_FILES: ClassVar[tuple[str, ...]] = (RESULTS_CSV, BUDGET, CONFIG)
    """What a finished curve cell holds besides its completion marker."""

    @property
    def results_json(self) -> Path:
        return self.path / self.RESULTS_JSON

    @property
    def results_csv(self) -> Path:
        return self.path / self.RESULTS_CSV

    @property
    def per_recording_csv(self) -> Path:
        return self.path / self.PER_RECORDING_CSV

    @property
    def results_md(self) -> Path:
        return self.path / self.RESULTS_MD

    @property
    def weights(self) -> Path:
        return self.path / self.WEIGHTS

    @property
    def predictions(self) -> Path:
        return self.path / self.PREDICTIONS

    @property
    def embeddings(self) -> Path:
        return self.path / self.EMBEDDINGS

    @property
    def manifest(self) -> Path:
        return self.path / self.MANIFEST

    @property
    def tracks(self) -> Path:
        return self.path / self.TRACKS

    @property
    def plots_dir(self) -> Path:
        return self.path / self.PLOTS

    @property
    def report_md(self) -> Path:
        return self.path / self.REPORT_MD

    @property
    def report_html(self) -> Path:
        return self.path / self.REPORT_HTML

    @property
    def dead_reckoning(self) -> Path:
        return self.path / self.DEAD_RECKONING

    @property
    def checkpoints(self) -> Path:
        return self.path / self.CHECKPOINTS

    @property
    def selection_inputs(self) -> Path:
        return self.path / self.SELECTION_INPUTS

    @property
    def traceback(self) -> Path:
        return self.path / self.TRACEBACK

    @property
    def budget(self) -> Path:
        return self.path / self.BUDGET

    @property
    def config(self) -> Path:
        return self.path / self.CONFIG

    @property
    def complete_marker(self) -> Path:
        return self.path / self.COMPLETE

    def missing(self, names: Iterable[str]) -> list[str]:
        """The files among ``names`` that are not in the folder, in the order given."""
        return [n for n in names if not (self.path / n).is_file()]

    def is_complete(self) -> bool:
        """Whether the folder holds a finished run: its completion marker is there (what a
        rerun without ``--force`` refuses to replace)."""
        return self.complete_marker.is_file()

    def problem(self, required: Iterable[str] = ()) -> str | None:
        """Why the folder cannot be reused as finished, in words (None when it can): it has no
        completion marker, or a file the marker vouches for (``required`` among them) is
        missing, unreadable or changed since it was written
        (:func:`~dadyn.integrity.marker_problem`)."""
        return marker_problem(self.path, required)
