"""A comparison's markdown and JSON on hand-made tables, and the report module's import."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from dadyn.compare import CRITERION, FULL, ZERO_SHOT, Cell, best_combination, best_line
from dadyn.compare.analyse import DIVERGENCE_COLUMNS
from dadyn.compare.outputs import json_payload, markdown_report, plot
from dadyn.evaluate import METRIC_COLUMNS
from dadyn.experiment import ExperimentConfig


def _table(std: float) -> pd.DataFrame:
    """One combination's zero-shot row, metric k having mean 0.1·(k+1) and the given std."""
    row: dict[str, object] = {"aligner": "mmd", "encoder": "cnn", "variant": FULL,
                              "model": ZERO_SHOT, "n_seeds": np.int64(2)}  # fmt: skip
    for k, metric in enumerate(METRIC_COLUMNS):
        row[f"{metric}_mean"] = 0.1 * (k + 1)
        row[f"{metric}_std"] = std
    return pd.DataFrame([row])


def _divergence() -> pd.DataFrame:
    rows = [("mmd", "cnn", FULL, 0, "mmd loss", 0.5, 0.25, True),
            ("mmd", "cnn", FULL, 1, "mmd loss", 0.5, 0.75, False)]  # fmt: skip
    return pd.DataFrame(rows, columns=DIVERGENCE_COLUMNS)


def test_markdown_rows_and_divergence_section() -> None:
    table = _table(0.01)
    md = markdown_report(table, best_combination(table), _divergence(), n_seeds=2)
    want_row = "| mmd | cnn | full | AE source head | " + " | ".join(
        f"{0.1 * (k + 1):.4f} ± 0.0100" for k in range(len(METRIC_COLUMNS))
    )
    assert want_row + " |" in md.splitlines()
    assert "over 2 seed(s) of RMSE and MAE" in md
    assert best_line(best_combination(table)) + "." in md.splitlines()
    assert (
        "| mmd | cnn | full | mmd loss | 0.5000 ± 0.0000 | 0.5000 ± 0.3536 | 1 of 2 seeds |" in md
    )


def test_markdown_with_one_seed_and_no_none_aligner() -> None:
    table = _table(float("nan"))
    empty = pd.DataFrame(columns=DIVERGENCE_COLUMNS)
    md = markdown_report(table, best_combination(table), empty, n_seeds=1)
    assert "| mmd | cnn | full | AE source head | 0.1000 | 0.2000 |" in md
    assert "±" not in md.split("## Divergence")[0].split("\n", 4)[4]
    assert md.endswith("(needs the `none` aligner in the grid)\n")


def test_json_payload_nulls_and_cells() -> None:
    table = _table(float("nan"))
    cell = Cell("mmd", "cnn", "no_dyn", 1, ExperimentConfig())
    payload = json_payload([cell], {cell.key: "rerun"}, table, None, _divergence())
    text = json.dumps(payload)
    back = json.loads(text)
    assert back["criterion"] == CRITERION and back["best"] is None
    assert back["best_line"] == "no finished combination to rank"
    assert back["rows"][0]["rmse_vx_std"] is None and back["rows"][0]["n_seeds"] == 2
    assert back["cells"] == [{"key": "mmd-cnn-no_dyn-seed1", "aligner": "mmd", "encoder": "cnn",
                              "variant": "no_dyn", "point": {}, "seed": 1, "status": "rerun",
                              "folder": "cells/mmd-cnn-no_dyn-seed1"}]  # fmt: skip
    assert [d["reduced"] for d in back["divergence"]] == [True, False]


def test_plot_is_png_and_svg() -> None:
    images = plot(_table(0.01))
    assert images["png"][:8] == b"\x89PNG\r\n\x1a\n"
    assert b"<svg" in images["svg"][:500] and ZERO_SHOT.encode() in images["svg"]


@pytest.mark.slow
def test_outputs_module_imports_first() -> None:
    """``dadyn.compare.outputs`` imports first in a fresh interpreter (the other order every
    test here takes)."""
    code = "import dadyn.compare.outputs; from dadyn.compare import run_compare, best_line, plan"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
