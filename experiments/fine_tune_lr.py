"""The whole-network fine-tune's learning rate, chosen on the target's validation recording.

Each scale is one ``FineTuneRow(part="all", lr_scale=s)`` of the same run (the same
pre-trained source-only network), under ``--target-minutes M``; the table prints every
scale's test RMSE and its best validation epoch and MSE (the MSE of the standardised labels,
what the early stopping compares)::

    python experiments/fine_tune_lr.py --minutes 1,5 --scales 1,0.3,0.1,0.03 --seed 0

The scale is chosen by the validation MSE, not by the test error.
"""

from __future__ import annotations

from typing import Annotated

import numpy as np
import typer

from dadyn.config_file import experiment_config
from dadyn.experiment import FINE_TUNED, FineTuneRow, run_experiment

app = typer.Typer(add_completion=False)


def _numbers(text: str) -> list[float]:
    return [float(v) for v in text.split(",")]


@app.command()
def main(
    minutes: Annotated[str, typer.Option(help="Comma-separated label budgets.")] = "1,5",
    scales: Annotated[str, typer.Option(help="Comma-separated lr scales.")] = "1,0.3,0.1,0.03",
    seed: Annotated[int, typer.Option(help="The run's seed.")] = 0,
) -> None:
    """Print, per budget and scale: RMSE vx/vy/wz, best validation epoch and its MSE."""
    print("| minutes | lr scale | best epoch | val MSE | RMSE vx | RMSE vy | RMSE wz |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    for m in _numbers(minutes):
        cfg = experiment_config(None, {"seed": seed}, [f"target_labels.minutes={m:g}"])
        rows = tuple(
            FineTuneRow(f"{FINE_TUNED} ×{s:g}", ("target",), part="all", lr_scale=s)
            for s in _numbers(scales)
        )
        res = run_experiment(cfg, rows=rows)
        for s, row in zip(_numbers(scales), rows, strict=True):
            val = res.histories[row.name].losses["val_mse"]
            got = res.table[res.table["model"] == row.name].iloc[0]
            print(
                f"| {m:g} | {s:g} | {int(np.argmin(val)) + 1} | {min(val):.4f} | "
                f"{got['rmse_vx']:.4f} | {got['rmse_vy']:.4f} | {got['rmse_wz']:.4f} |"
            )


if __name__ == "__main__":
    app()
