"""Planning: cell order, ablations, plugin parameters, and bad input (flags, overrides, grids,
presets) refused in a line or two before any run."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from dadyn import registry as reg
from dadyn.cli import app
from dadyn.compare import FULL, CompareError, CompareGrid, cell_dir, plan
from tests.compare.toy import compare_args, runner, toy_grid


def _grid(data_dirs, **kw) -> CompareGrid:
    return toy_grid(data_dirs, **{"aligners": ("mmd", "kl"), "seeds": 1, **kw})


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
    assert {c.variant for c in cells[:8]} == {FULL}
    assert cell_dir(Path("out"), cells[8]) == Path("out/cells/mmd-cnn-no_dyn-seed0")


def test_the_base_configs_encoder_params_reach_the_cells_of_that_encoder(data_dirs) -> None:
    grid = toy_grid(data_dirs, aligners=("mmd",), encoders=("cnn", "gru"), seeds=1)
    base = {**grid.base, "encoder": {"name": "cnn", "params": {"last_sample": True}}}
    grid = dataclasses.replace(grid, base=base, encoder_params={"cnn": {"dense": False}})
    by = {c.key: c.config for c in plan(grid)}
    assert by["mmd-cnn-seed0"].encoder.params["last_sample"] is True
    assert by["mmd-cnn-seed0"].encoder.params["dense"] is False
    assert by["mmd-gru-seed0"].encoder.params["last_sample"] is False


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"aligners": ()}, "no aligner to compare"),
        ({"encoders": ("cnn", "cnn")}, "encoder name 'cnn' twice"),
        ({"seeds": True}, "seeds must be a positive number of seeds, got True"),
        ({"ablations": ("dyn", "dyn")}, "an ablation is named twice: dyn, dyn"),
        ({"reference": "none"}, "reference aligner 'none' is not compared (aligners: mmd, kl)"),
    ],
)
def test_plan_refuses_a_bad_grid(data_dirs, kw: dict, message: str) -> None:
    with pytest.raises(CompareError) as err:
        plan(_grid(data_dirs, **kw))
    assert str(err.value) == message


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
        (["--reference", "kl"],
         "error: reference aligner 'kl' is not compared (aligners: mmd, none)"),
        (["-o", "aligner.params.sigma=0.5"],
         "error: -o aligner.params.sigma=0.5: compare sets aligner per cell; use --aligners, "
         "and -o aligners.<name>.<parameter>=<value> for parameters"),
        (["-o", "seed=3"], "error: -o seed=3: compare sets seed per cell; use --seeds"),
        (["-o", "aligners.mmd.sigma=-1"],
         "error: aligner 'mmd' with encoder 'cnn': invalid experiment config: "
         "aligner.params.sigma: Input should be greater than 0 (got -1)"),
        (["-o", "aligners.kl.ridge=1"],
         "error: parameters given for aligner 'kl', which is not compared (aligners: mmd, none)"),
        (["-o", "train.lamda_dyn=0"],
         "error: invalid experiment config: train.lamda_dyn: Extra inputs are not permitted "
         "(got 0)"),
        (["--grid", "train.lamda_align=0,0.5"],
         "error: grid train.lamda_align=0: train.lamda_align: Extra inputs are not permitted "
         "(did you mean 'lambda_align'?)"),
        (["--grid", "trian.lambda_align=0"],
         "error: grid trian.lambda_align=0: trian: Extra inputs are not permitted "
         "(did you mean 'train'?)"),
        (["--grid", "train.lambda_align=0,x"],
         "error: grid train.lambda_align=x: train.lambda_align: Input should be a valid number, "
         "unable to parse string as a number (got 'x')"),
        (["--grid", "window.length=20,2.5"],
         "error: grid window.length=2.5: window.length: Input should be a valid integer, got a "
         "number with a fractional part (got 2.5)"),
        (["--grid", "train.lambda_align="],
         "error: grid key 'train.lambda_align' has no value (a grid of no cells): give "
         "train.lambda_align=V1,..."),
        (["--grid", "train.lambda_align=0,,1"],
         "error: grid key 'train.lambda_align' has an empty value in '0, , 1'"),
        (["--grid", "train.lambda_align=0,0.0"],
         "error: grid key 'train.lambda_align' has the value '0.0' twice"),
        (["--grid", "train.lambda_align=0", "--grid", "train.lambda_align=1"],
         "error: grid key 'train.lambda_align' is given twice"),
        (["--grid", "seed=1,2"], "error: grid key 'seed': compare sets it per cell; use --seeds"),
        (["--grid", "aligner.name=kl"],
         "error: grid key 'aligner.name': compare sets it per cell; use --aligners"),
        (["--grid", "lambda_align"],
         "error: --grid lambda_align: give KEY=V1,V2,... (--grid train.lambda_align=0,0.5)"),
        (["--grid", "aligner.params.sigma=0.5"],
         "error: grid point aligner.params.sigma=0.5: aligner 'none' with encoder 'cnn': "
         "invalid experiment config: aligner.params.sigma: Extra inputs are not permitted "
         "(got 0.5)"),
        (["--grid", "train.lambda_align=0,1,2", "--max-cells", "10"],
         "error: the grid has 12 cells, more than --max-cells 10; sweep fewer values or raise "
         "--max-cells"),
        (["--grid", "train.lambda_align=0,1", "--ablations", "align"],
         "error: ablation 'align' sets train.lambda_align, which the grid sweeps; drop one"),
        (["--max-cells", "0"], "error: --max-cells must be at least 1, got 0"),
        (["--preset", "sweep"],
         "error: --preset sweep: no such preset; grid presets: ablations, aligners, "
         "lambda-sweep; experiment presets: paper, recommended"),
    ],
)  # fmt: skip
def test_bad_input_is_refused_before_anything_runs(
    data_dirs, tmp_path: Path, extra: list[str], message: str
) -> None:
    out = tmp_path / "cmp"
    res = runner.invoke(app, [*compare_args(data_dirs, out), *extra])
    assert res.exit_code == 1, res.output
    assert res.stderr.strip() == message
    assert not out.exists()


def test_a_bad_base_config_is_not_blamed_on_a_grid_value(data_dirs, tmp_path: Path) -> None:
    out = tmp_path / "cmp"
    extra = ["-o", "train.lamda_dyn=0", "--grid", "train.lambda_align=0,0.5"]
    res = runner.invoke(app, [*compare_args(data_dirs, out), *extra])
    assert res.exit_code == 1, res.output
    assert res.stderr.strip() == (
        "error: grid point train.lambda_align=0: train.lamda_dyn: Extra inputs are not "
        "permitted (did you mean 'lambda_dyn'?)"
    )
    assert not out.exists()
