"""Row sets are a plugin group: the built-ins through entry points, a third party's alike."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pytest

from dadyn.errors import DadynError
from dadyn.experiment import (
    BASELINE_ROWS,
    PAPER_ROWS,
    ExperimentConfig,
    FittedRow,
    RowSet,
    RowSpec,
    resolve_config,
    resolve_rows,
    run_experiment,
)
from dadyn.registry import UnknownPluginError, registry
from dadyn.testing import check_row_set


@dataclass(frozen=True)
class ZeroRow(RowSpec):
    """Predicts zero everywhere: a row from a third party."""

    def fit(self, ctx) -> FittedRow:
        return FittedRow(predict=lambda ws: np.zeros((len(ws), 3), np.float32))


class ZeroRows(RowSet):
    name = "zeros"

    def specs(self) -> tuple[RowSpec, ...]:
        return (ZeroRow("zero", ("source",)),)


class ClashingRows(RowSet):
    name = "clash"

    def specs(self) -> tuple[RowSpec, ...]:
        return (ZeroRow("gyro", ("source",)),)


def test_the_built_in_sets_come_from_entry_points() -> None:
    infos = {i.name: i for i in registry("rows").infos()}
    assert {"paper", "few-shot", "baselines", "all"} <= set(infos)
    assert all(infos[n].source == "entry-point" for n in ("paper", "baselines"))
    assert resolve_rows("paper,baselines") == PAPER_ROWS + BASELINE_ROWS


def test_a_registered_set_runs_like_a_built_in_one(toy_data) -> None:
    with registry("rows").registered(ZeroRows):
        cfg = ExperimentConfig(rows="zeros,baselines")
        assert resolve_config(cfg).rows == "zeros,baselines"
        res = run_experiment(cfg, data=toy_data)
    assert list(res.table["model"]) == ["zero", "gyro", "mean", "ridge"]
    zero = res.table.set_index("model").loc["zero"]
    labels = toy_data.target.splits["test"].labelled().by_recording()
    want = np.mean([np.sqrt(np.mean(ws.y().numpy()[:, 0] ** 2)) for ws in labels.values()])
    assert zero["rmse_vx"] == pytest.approx(want, rel=1e-5)
    assert res.row_specs[0]["spec"] == f"{__name__}:ZeroRow"
    assert res.row_specs[1]["predicts"] == ["wz"] and res.row_specs[1]["trains_on"] == []


def test_an_unknown_set_is_named_with_the_installed_ones() -> None:
    with pytest.raises(
        UnknownPluginError, match=r"unknown rows plugin 'papr'.*Did you mean 'paper'"
    ):
        resolve_config(ExperimentConfig(rows="paper,papr"))


@pytest.mark.parametrize("rows", ["", "paper,", " , paper"])
def test_an_empty_set_name_is_refused(rows: str) -> None:
    with pytest.raises(DadynError, match="name one row set or several joined by commas"):
        resolve_rows(rows)


def test_two_sets_may_not_give_different_rows_one_name() -> None:
    with (
        registry("rows").registered(ClashingRows),
        pytest.raises(DadynError, match="row 'gyro' of set 'clash' differs"),
    ):
        resolve_rows("baselines,clash")


@pytest.mark.parametrize("name", ["paper", "few-shot", "baselines", "all"])
def test_the_built_in_sets_conform(name: str) -> None:
    check_row_set(registry("rows").load(name))


class TwiceRows(RowSet):
    name = "twice"

    def specs(self) -> tuple[RowSpec, ...]:
        return (ZeroRow("zero", ("source",)), ZeroRow("zero", ("target",)))


class EmptyRows(RowSet):
    name = "empty"

    def specs(self) -> tuple[RowSpec, ...]:
        return ()


class ListRows(RowSet):
    name = "list"

    def specs(self) -> tuple[RowSpec, ...]:
        return [ZeroRow("zero", ("source",))]  # type: ignore[return-value]


@dataclass(frozen=True)
class ClaimsAGraphRow(ZeroRow):
    """Says export can rebuild it, but gives no graph form."""

    has_graph: ClassVar[bool] = True


class ClaimingRows(RowSet):
    name = "claiming"

    def specs(self) -> tuple[RowSpec, ...]:
        return (ClaimsAGraphRow("claims", ("source",)),)


@pytest.mark.parametrize(
    ("cls", "message"),
    [
        (ClaimingRows, "has_graph is true but it does not implement graph"),
        (TwiceRows, "names a row twice"),
        (EmptyRows, "non-empty tuple of RowSpec"),
        (ListRows, "non-empty tuple of RowSpec"),
    ],
)
def test_a_broken_set_fails_the_check(cls, message: str) -> None:
    with pytest.raises(AssertionError, match=message):
        check_row_set(cls)
