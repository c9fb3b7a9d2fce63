"""The ensemble's figures in docs/method.md ("Recurrent ensembles"): the `deepvl` ensemble as
the baselines' encoder (target-only and source-only), beside the `ridge` row, scored against
the labels and the truth, and each ensemble row's 50/90/95 % interval coverage and NLL under
``calibration = none``, ``split`` and ``weighted``, from one training of each row::

    python experiments/ensemble_intervals.py --epochs 2 --seed 0 --out runs/ensemble-intervals.json

The calibrations are applied to the same fitted rows (:func:`dadyn.experiment.calibration.
calibrated`), so their differences are the calibration's alone. Writes a JSON of every
row × calibration's per-recording-averaged columns and prints a markdown table.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import pandas as pd

from dadyn.atomic import atomic_write_text
from dadyn.evaluate import average_over_recordings, evaluate_recordings
from dadyn.experiment import ExperimentConfig, RowContext, label_scales, load_dataset
from dadyn.experiment.baseline_rows import BASELINE_ROWS
from dadyn.experiment.calibration import calibrated
from dadyn.experiment.rows import SOURCE_ONLY, TARGET_ONLY, SupervisedRow
from dadyn.experiment.run import seed_everything
from dadyn.progress import NullReporter
from dadyn.train import TrainConfig

COLUMNS = (
    "rmse_vx",
    "rmse_vy",
    "rmse_wz",
    "rmse_true_vx",
    "rmse_true_vy",
    "rmse_true_wz",
    "cover90_true_vx",
    "cover90_true_vy",
    "cover90_vx",
    "cover90_vy",
    "nll_true_vx",
    "nll_true_vy",
)


def measure(epochs: int, seed: int) -> pd.DataFrame:
    """Each row (× calibration for the ensemble rows), averaged over target test recordings."""
    config = ExperimentConfig(
        baseline_encoder={"name": "deepvl"}, train=TrainConfig(epochs=epochs), seed=seed
    )
    seed_everything(seed)
    data = load_dataset(config)
    ctx = RowContext(config, data, NullReporter(), label_scales(data))
    test, scale = data.target.splits["test"], ctx.label_scales["target"]
    frames = []
    specs = [
        SupervisedRow(TARGET_ONLY, ("target",), seed_offset=1),
        SupervisedRow(SOURCE_ONLY, ("source",), seed_offset=3),
        *[r for r in BASELINE_ROWS if r.name == "ridge"],
    ]
    for spec in specs:
        t0 = time.perf_counter()
        fitted = spec.fit(ctx)
        print(f"{spec.name}: fitted in {time.perf_counter() - t0:.0f} s", flush=True)
        methods = ("none", "split", "weighted") if fitted.predict_std is not None else ("none",)
        for method in methods:
            cal_ctx = dataclasses.replace(
                ctx, config=config.model_copy(update={"calibration": method})
            )
            row = calibrated(fitted, cal_ctx)
            std = None if row.predict_std is None else (lambda ws, r=row: r.predict_std(ws) * scale)
            name = f"{spec.name} [{method}]" if row.predict_std is not None else spec.name
            per = evaluate_recordings(name, lambda ws, r=row: r.predict(ws) * scale, test, std)
            frames.append(
                average_over_recordings(per).assign(**{"fit_s": time.perf_counter() - t0})
            )
    return pd.concat(frames, ignore_index=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--epochs", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    table = measure(args.epochs, args.seed)
    atomic_write_text(args.out, json.dumps(table.to_dict(orient="records"), indent=2), force=True)
    cols = [c for c in COLUMNS if c in table.columns]
    print("| model | " + " | ".join(cols) + " |")
    print("|---|" + "---:|" * len(cols))
    for _, r in table.iterrows():
        print(f"| {r['model']} | " + " | ".join(f"{r[c]:.4f}" for c in cols) + " |")


if __name__ == "__main__":
    main()
