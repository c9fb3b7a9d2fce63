"""Fast guards of what every run relies on: predictions in SI whatever the label scale, and
rows that see the label budget's windows only."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dadyn.experiment import Component, ExperimentConfig, RowContext, run_experiment
from dadyn.experiment.budget import apply_label_budget
from dadyn.experiment.config import TargetLabels
from dadyn.experiment.rows import FittedRow, RowSpec

SEEN: dict[str, int] = {}


@dataclass(frozen=True)
class LabelOracle(RowSpec):
    """Predicts each test window's own label in the heads' units (the label over the
    robot's divisor), and notes how many labelled target windows it was given."""

    def fit(self, ctx: RowContext) -> FittedRow:
        SEEN[self.name] = ctx.labelled("target", "train")

        def predict(ws):
            return (ws.y() / ctx.divisor(ws)).numpy()

        return FittedRow(predict=predict)


def test_predictions_are_multiplied_back_by_the_targets_label_scale(similarity_data) -> None:
    scale = similarity_data.target.scaling.label_scale
    assert not np.allclose(scale, 1.0), "the guard needs a label scale other than 1"
    cfg = ExperimentConfig(scaler=Component(name="similarity"))
    res = run_experiment(cfg, data=similarity_data, rows=[LabelOracle("oracle", ("target",))])
    row = res.table.set_index("model").loc["oracle"]
    for c in ("vx", "vy", "wz"):
        assert row[f"rmse_{c}"] < 1e-5 * float(np.abs(scale).max())


def test_rows_train_on_the_label_budget_alone(toy_data) -> None:
    budget = TargetLabels(minutes=0.5)
    cfg = ExperimentConfig(target_labels=budget)
    run_experiment(cfg, data=toy_data, rows=[LabelOracle("budget", ("target",))])
    run_experiment(ExperimentConfig(), data=toy_data, rows=[LabelOracle("all", ("target",))])
    budgeted, _ = apply_label_budget(cfg, toy_data)
    expected = len(budgeted.target.splits["train"].labelled())
    assert SEEN["budget"] == expected
    assert 0 < SEEN["budget"] < SEEN["all"]
