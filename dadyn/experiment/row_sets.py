"""The built-in row sets, registered under ``dadyn.rows`` as a third party's would be."""

from __future__ import annotations

from dadyn.experiment.baseline_rows import BASELINE_ROWS
from dadyn.experiment.row_set import RowSet
from dadyn.experiment.rows import FEW_SHOT_ROWS, PAPER_ROWS, RowSpec


class PaperRows(RowSet):
    """The five rows of the paper's Table I."""

    name = "paper"

    def specs(self) -> tuple[RowSpec, ...]:
        return PAPER_ROWS


class FewShotRows(RowSet):
    """Rows for a few labelled target minutes: fine-tunes, the target head, up-weighting."""

    name = "few-shot"

    def specs(self) -> tuple[RowSpec, ...]:
        return FEW_SHOT_ROWS


class BaselineRows(RowSet):
    """The gyro, the source's mean label and a ridge regression on the window."""

    name = "baselines"

    def specs(self) -> tuple[RowSpec, ...]:
        return BASELINE_ROWS


class AllRows(RowSet):
    """Every built-in row: the paper's, the few-shot rows and the baselines."""

    name = "all"

    def specs(self) -> tuple[RowSpec, ...]:
        return PAPER_ROWS + FEW_SHOT_ROWS + BASELINE_ROWS
