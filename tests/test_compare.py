"""`dadyn compare` end to end on the toy robots: cells, table, skip/rerun, divergences, errors."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch
from typer.testing import CliRunner

from dadyn import registry as reg
from dadyn.cli import app
from dadyn.compare import CRITERION, FULL, CompareGrid, plan
from dadyn.data.io import write_recording
from dadyn.evaluate import METRIC_COLUMNS
from dadyn.experiment import MODELS, ExperimentConfig
from tests.method.toy import toy_robot_recordings

runner = CliRunner()


KEYS = ["mmd-cnn-seed0", "mmd-cnn-seed1", "none-cnn-seed0", "none-cnn-seed1"]


@pytest.fixture(scope="module")
def data_dirs(tmp_path_factory) -> tuple[Path, Path]:
    root = tmp_path_factory.mktemp("robots")
    dirs = []
    for name, gain, seed in (("ucat", 2.0, 1), ("microcat", 1.0, 2)):
        folder = root / name
        folder.mkdir()
        for r in toy_robot_recordings(name, gain=gain, seed=seed):
            write_recording(r, folder / f"{r.recording_id}.parquet")
        dirs.append(folder)
    return dirs[0], dirs[1]


def _args(data_dirs, out: Path, *extra: str, aligners: str = "mmd,none") -> list[str]:
    return [
        "compare",
        "--source", "ucat",
        "--target", "microcat",
        "--aligners", aligners,
        "--encoders", "cnn",
        "--seeds", "2",
        "--epochs", "1",
        "--out", str(out),
        "--workers", "1",
        "--quiet",
        "-o", f"source.params.data_dir={data_dirs[0]}",
        "-o", f"target.params.data_dir={data_dirs[1]}",
        "-o", "train.batch_size=128",
        *extra,
    ]  # fmt: skip


@pytest.fixture(scope="module")
def compared(data_dirs, tmp_path_factory) -> tuple[Path, str]:
    out = tmp_path_factory.mktemp("compare") / "cmp"
    res = runner.invoke(app, _args(data_dirs, out), env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    return out, res.stdout


def test_cells_and_outputs(compared) -> None:
    out, stdout = compared
    assert sorted(p.name for p in (out / "cells").iterdir()) == KEYS
    for key in KEYS:
        manifest = json.loads((out / "cells" / key / "manifest.json").read_text())
        aligner, _, seed = key.split("-")
        assert manifest["config"]["aligner"]["name"] == aligner
        assert manifest["config"]["seed"] == int(seed.removeprefix("seed"))
        assert manifest["config"]["train"]["epochs"] == 1
    for name in ("compare.csv", "compare.md", "compare.json", "divergence.csv"):
        assert (out / name).stat().st_size > 0
    assert (out / "compare.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert b"<svg" in (out / "compare.svg").read_bytes()[:500]
    assert "cells: 4 run, 0 rerun (config changed or incomplete), 0 skipped" in stdout


def test_table_is_mean_and_std_of_the_cells(compared) -> None:
    out, _ = compared
    table = pd.read_csv(out / "compare.csv")
    assert len(table) == 2 * len(MODELS)
    assert list(table["model"]) == list(MODELS) * 2
    assert list(table["aligner"]) == ["mmd"] * 5 + ["none"] * 5
    assert set(table["encoder"]) == {"cnn"} and set(table["variant"]) == {FULL}
    assert (table["n_seeds"] == 2).all()
    for aligner in ("mmd", "none"):
        folders = [out / "cells" / f"{aligner}-cnn-seed{k}" for k in (0, 1)]
        cells = [pd.read_csv(f / "results.csv") for f in folders]
        for model in MODELS:
            row = table[(table["aligner"] == aligner) & (table["model"] == model)].iloc[0]
            for metric in METRIC_COLUMNS:
                values = np.array([c.loc[c["model"] == model, metric].item() for c in cells])
                assert row[f"{metric}_mean"] == pytest.approx(values.mean(), rel=1e-9)
                assert row[f"{metric}_std"] == pytest.approx(values.std(ddof=1), rel=1e-9)
    md = (out / "compare.md").read_text()
    first = table.iloc[0]
    assert f"{first['rmse_vx_mean']:.4f} ± {first['rmse_vx_std']:.4f}" in md


def test_best_combination(compared) -> None:
    out, stdout = compared
    table = pd.read_csv(out / "compare.csv")
    zero_shot = table[table["model"] == "AE source head"].set_index("aligner")
    winner = zero_shot["rmse_vx_mean"].idxmin()
    row = zero_shot.loc[winner]
    line = (
        "best on the zero-shot row (AE source head, lowest mean RMSE vx over 2 seed(s), "
        f"ablations excluded): aligner {winner}, encoder cnn, RMSE vx "
        f"{row['rmse_vx_mean']:.4f} ± {row['rmse_vx_std']:.4f} m/s"
    )
    assert line in stdout
    payload = json.loads((out / "compare.json").read_text())
    assert payload["best_line"] == line and payload["criterion"] == CRITERION
    assert payload["best"]["aligner"] == winner
    assert line + "." in (out / "compare.md").read_text()


def test_divergence_against_none(compared) -> None:
    out, _ = compared
    div = pd.read_csv(out / "divergence.csv")
    assert list(div.columns) == [
        "aligner", "encoder", "seed", "measure", "none", "aligned", "reduced"
    ]  # fmt: skip
    assert list(div["aligner"]) == ["mmd", "mmd"] and list(div["seed"]) == [0, 1]
    assert set(div["measure"]) == {"mmd loss"}
    assert (div["reduced"] == (div["aligned"] < div["none"])).all()

    from dadyn_aligners.mmd import MmdAligner

    with np.load(out / "cells" / "none-cnn-seed1" / "embeddings.npz") as npz:
        zs, zt = torch.from_numpy(npz["latents_source"]), torch.from_numpy(npz["latents_target"])
    assert len(zs) <= 1000 and len(zt) <= 1000
    want = MmdAligner(latent_dim=zs.shape[1])(zs.double(), zt.double()).item()
    assert div.loc[1, "none"] == pytest.approx(want, rel=1e-6)


def test_second_run_skips_and_a_stale_cell_is_rerun(compared, data_dirs) -> None:
    out, _ = compared
    mtimes = {k: (out / "cells" / k / "results.json").stat().st_mtime_ns for k in KEYS}
    res = runner.invoke(app, _args(data_dirs, out), env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    assert "cells: 0 run, 0 rerun (config changed or incomplete), 4 skipped" in res.stdout
    assert {k: (out / "cells" / k / "results.json").stat().st_mtime_ns for k in KEYS} == mtimes

    stale = out / "cells" / "none-cnn-seed1"
    manifest = json.loads((stale / "manifest.json").read_text())
    manifest["config"]["train"]["lr"] = 0.5
    (stale / "manifest.json").write_text(json.dumps(manifest))
    before = pd.read_csv(stale / "results.csv")
    res = runner.invoke(app, _args(data_dirs, out), env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    assert "cells: 0 run, 1 rerun (config changed or incomplete), 3 skipped" in res.stdout
    after = {k: (out / "cells" / k / "results.json").stat().st_mtime_ns for k in KEYS}
    assert [k for k in KEYS if after[k] != mtimes[k]] == ["none-cnn-seed1"]
    fixed = json.loads((stale / "manifest.json").read_text())
    assert fixed["config"]["train"]["lr"] == 1e-3
    pd.testing.assert_frame_equal(pd.read_csv(stale / "results.csv"), before)
    payload = json.loads((out / "compare.json").read_text())
    assert {c["key"]: c["status"] for c in payload["cells"]} == {
        "mmd-cnn-seed0": "skipped",
        "mmd-cnn-seed1": "skipped",
        "none-cnn-seed0": "skipped",
        "none-cnn-seed1": "rerun",
    }


def _grid(data_dirs, **kw) -> CompareGrid:
    base = ExperimentConfig().model_dump(mode="json")
    base["source"]["params"] = {"data_dir": str(data_dirs[0])}
    base["target"]["params"] = {"data_dir": str(data_dirs[1])}
    return CompareGrid(base=base, **{"aligners": ("mmd", "kl"), "seeds": 1, **kw})


def test_plan_ablations_and_plugin_params(data_dirs) -> None:
    cells = plan(
        _grid(
            data_dirs,
            ablations=("dyn", "align"),
            seeds=2,
            aligner_params={"kl": {"ridge": 0.1}},
            encoders=("cnn", "gru"),
        )
    )
    keys = [c.key for c in cells]
    assert keys[:8] == [
        f"{a}-{e}-seed{k}" for a in ("mmd", "kl") for e in ("cnn", "gru") for k in (0, 1)
    ]
    assert keys[8:] == ["mmd-cnn-no_dyn-seed0", "mmd-cnn-no_dyn-seed1",
                        "mmd-cnn-no_align-seed0", "mmd-cnn-no_align-seed1"]  # fmt: skip
    by = {c.key: c.config for c in cells}
    assert by["mmd-cnn-no_dyn-seed1"].train.lambda_dyn == 0
    assert by["mmd-cnn-no_dyn-seed1"].train.lambda_align == 0.5
    assert by["mmd-cnn-no_align-seed0"].train.lambda_align == 0
    assert by["kl-gru-seed0"].aligner.params == {"ridge": 0.1, "direction": "symmetric"}
    assert by["mmd-gru-seed1"].encoder.params["hidden"] == 32


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--aligners", "mmd,mdd"],
         f"error: unknown aligners plugin 'mdd'; installed: {', '.join(reg.aligners.names())}. "
         "Did you mean 'mmd'?"),
        (["--encoders", "cnn,gur"],
         f"error: unknown encoders plugin 'gur'; installed: {', '.join(reg.encoders.names())}. "
         "Did you mean 'gru'?"),
        (["--seeds", "0"], "error: --seeds must be a positive whole number of seeds, got '0'"),
        (["--seeds", "two"], "error: --seeds must be a positive whole number of seeds, got 'two'"),
        (["--aligners", "mmd,,kl"], "error: --aligners has an empty name in 'mmd,,kl'"),
        (["--aligners", "mmd,mmd"], "error: --aligners names 'mmd' twice"),
        (["--ablations", "dyn,dny"],
         "error: unknown ablation 'dny'; choose from: align, dyn"),
        (["--workers", "0"], "error: --workers must be at least 1, got 0"),
        (["-o", "aligner.params.sigma=0.5"],
         "error: -o aligner.params.sigma=0.5: compare sets aligner per cell; use --aligners, "
         "and -o aligners.<name>.<parameter>=<value> for parameters"),
        (["-o", "seed=3"], "error: -o seed=3: compare sets seed per cell; use --seeds"),
        (["-o", "aligners.mmd.sigma=-1"],
         "error: aligner 'mmd' with encoder 'cnn': invalid experiment config:\n"
         "  aligner.params.sigma: Input should be greater than 0 (got -1)"),
        (["-o", "aligners.kl.ridge=1"],
         "error: parameters given for aligner 'kl', which is not compared (aligners: mmd, none)"),
        (["-o", "train.lamda_dyn=0"],
         "error: invalid experiment config:\n"
         "  train.lamda_dyn: Extra inputs are not permitted (got 0)"),
    ],
)  # fmt: skip
def test_bad_input_is_refused_before_anything_runs(
    data_dirs, tmp_path: Path, extra: list[str], message: str
) -> None:
    out = tmp_path / "cmp"
    res = runner.invoke(app, [*_args(data_dirs, out), *extra])
    assert res.exit_code == 1, res.output
    assert res.stderr.strip() == message
    assert not out.exists()


def test_two_workers_match_one(compared, data_dirs, tmp_path: Path) -> None:
    if (os.cpu_count() or 1) < 2:
        pytest.skip("needs two cores")
    out = tmp_path / "parallel"
    args = _args(data_dirs, out, aligners="none")
    args[args.index("--workers") + 1] = "2"
    res = runner.invoke(app, args, env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    assert "cells: 2 run" in res.stdout
    ref, _ = compared
    for key in ("none-cnn-seed0", "none-cnn-seed1"):
        got = pd.read_csv(out / "cells" / key / "results.csv")
        want = pd.read_csv(ref / "cells" / key / "results.csv")
        pd.testing.assert_frame_equal(got, want)
