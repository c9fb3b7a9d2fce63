"""Reports rendered from a saved run folder, and `dadyn report` on complete and broken ones."""

from __future__ import annotations

import base64
import json
import re
import shutil
import xml.etree.ElementTree as ET
from html import escape
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from dadyn.cli import app
from dadyn.experiment import (
    AE_JOINT_HEAD,
    AE_SOURCE_HEAD,
    PAPER_ROWS,
    SOURCE_ONLY,
    ExperimentConfig,
    run_experiment,
)
from dadyn.report.plots import alignment_panels
from dadyn.report.render import render_report
from dadyn.report.run_folder import write_run
from dadyn.report.saved import RunFolderError, load_run
from dadyn.report.tables import markdown_table
from dadyn.run_folder import RunFolder
from dadyn.train import TrainConfig

pytestmark = pytest.mark.slow
"""Every test here renders a run trained by the session fixtures, or trains one."""

runner = CliRunner()
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _plot_names(run_dir: Path) -> list[str]:
    run = load_run(run_dir)
    return [
        "alignment_pca",
        *(f"predictions_{rid}" for rid in run.recordings),
        *(f"trajectory_{rid}" for rid in run.recordings if rid in run.tracks),
        "training_curves",
        "errors",
    ]


def _derived(run_dir: Path) -> dict[Path, bytes]:
    files = [run_dir / "report.md", run_dir / "report.html", *(run_dir / "plots").iterdir()]
    return {p.relative_to(run_dir): p.read_bytes() for p in files}


def _no_training(*args, **kwargs):
    raise AssertionError("dadyn report must not train or load weights")


@pytest.fixture(scope="module")
def cli_render(saved_run, written_run, tmp_path_factory):
    """`dadyn report` on the saved results only, over stale copies of the report files."""
    out = tmp_path_factory.mktemp("rendered") / "run"
    shutil.copytree(saved_run, out)
    assert not (out / "weights.pt").exists()
    shutil.copytree(written_run / "plots", out / "plots")
    (out / "report.md").write_text("stale")
    (out / "report.html").write_text("stale")
    (out / "plots" / "errors.png").write_bytes(b"stale")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr("dadyn.experiment.run_experiment", _no_training)
        mp.setattr("dadyn.train.train_autoencoder", _no_training)
        mp.setattr("dadyn.train.train_regressor", _no_training)
        mp.setattr("torch.load", _no_training)
        res = runner.invoke(app, ["report", str(out)])
    return out, res


@pytest.fixture(scope="module")
def rendered(cli_render) -> Path:
    return cli_render[0]


def test_cli_rerenders_from_saved_files_and_overwrites(cli_render, written_run: Path) -> None:
    run_dir, res = cli_render
    assert res.exit_code == 0, res.output
    assert res.stdout.splitlines() == [
        f"report: {run_dir / 'report.html'} and {run_dir / 'report.md'}",
        f"plots: {len(_plot_names(run_dir))} figures, PNG and SVG, in {run_dir / 'plots'}/",
    ]
    assert _derived(run_dir) == _derived(written_run)


def test_write_run_renders_plots_and_report(written_run: Path) -> None:
    for name in _plot_names(written_run):
        for ext in ("png", "svg"):
            assert (written_run / "plots" / f"{name}.{ext}").stat().st_size > 1000
    assert (written_run / "report.html").is_file()
    assert (written_run / "report.md").is_file()


def test_plots_are_png_and_svg(rendered: Path) -> None:
    names = _plot_names(rendered)
    assert sorted(p.name for p in (rendered / "plots").iterdir()) == sorted(
        f"{n}.{ext}" for n in names for ext in ("png", "svg")
    )
    for n in names:
        assert (rendered / "plots" / f"{n}.png").read_bytes().startswith(PNG_MAGIC)
        root = ET.fromstring((rendered / "plots" / f"{n}.svg").read_bytes())
        assert root.tag.endswith("svg")
    assert not [p for p in rendered.rglob(".*")], "temporary files left behind"


def test_html_is_self_contained(rendered: Path) -> None:
    page = (rendered / "report.html").read_text(encoding="utf-8")
    srcs = re.findall(r'src="([^"]*)"', page)
    assert srcs and all(s.startswith("data:image/png;base64,") for s in srcs)
    assert 'src="http' not in page
    assert "<link" not in page and "<script" not in page and "url(" not in page
    inlined = sorted(base64.b64decode(s.split(",", 1)[1]) for s in srcs)
    files = sorted(p.read_bytes() for p in (rendered / "plots").glob("*.png"))
    assert inlined == files


def test_report_md_holds_table_plots_config_and_manifest(rendered: Path) -> None:
    run = load_run(rendered)
    md = (rendered / "report.md").read_text(encoding="utf-8")
    assert markdown_table(run.table) in md
    linked = re.findall(r"!\[[^\]]*\]\((plots/[^)]+\.png)\)", md)
    assert linked == [f"plots/{n}.png" for n in _plot_names(rendered)]
    assert all((rendered / p).is_file() for p in linked)
    block = re.search(r"## Config\n\n```json\n(.*?)\n```", md, re.S)
    assert block is not None
    assert json.loads(block.group(1)) == run.manifest["config"]
    assert f"| seed | {run.manifest['seed']} |" in md
    assert f"| git revision | {run.manifest['git_revision'] or 'unknown'}" in md
    assert f"| version: torch | {run.manifest['versions']['torch']} |" in md
    page = (rendered / "report.html").read_text(encoding="utf-8")
    assert f"<td>{run.table['model'].iloc[0]}</td>" in page
    assert escape(json.dumps(run.manifest["config"], indent=2)) in page


def test_missing_ground_truth_is_said(run_copy: Path) -> None:
    with np.load(run_copy / "embeddings.npz") as npz:
        kept = {k: npz[k] for k in npz.files if not k.startswith("labels/")}
    np.savez_compressed(run_copy / "embeddings.npz", **kept)
    render_report(run_copy)
    md = (run_copy / "report.md").read_text(encoding="utf-8")
    rid = load_run(run_copy).recordings[0]
    assert f"holds no labels for this recording (embeddings.npz has no labels/{rid})" in md


@pytest.mark.parametrize("missing", RunFolder.REQUIRED_FILES)
def test_incomplete_folder_names_the_missing_file(run_copy: Path, missing: str) -> None:
    (run_copy / missing).unlink()
    with pytest.raises(RunFolderError) as err:
        load_run(run_copy)
    assert str(err.value) == f"{run_copy} is an incomplete run folder: {missing} is missing"


def test_cli_fails_on_a_folder_without_predictions(run_copy: Path) -> None:
    (run_copy / "predictions.npz").unlink()
    res = runner.invoke(app, ["report", str(run_copy)])
    assert res.exit_code == 1
    assert res.stderr == (
        f"error: {run_copy} is an incomplete run folder: predictions.npz is missing\n"
    )
    assert not (run_copy / "report.html").exists()
    assert not (run_copy / "plots").exists()


def test_cli_errors_for_other_broken_folders(run_copy: Path, tmp_path: Path) -> None:
    (run_copy / "manifest.json").unlink()
    (run_copy / "embeddings.npz").unlink()
    res = runner.invoke(app, ["report", str(run_copy)])
    assert res.exit_code == 1
    assert res.stderr.strip() == (
        f"error: {run_copy} is an incomplete run folder: "
        "embeddings.npz and manifest.json are missing"
    )
    res = runner.invoke(app, ["report", str(tmp_path / "nope")])
    assert res.exit_code == 1
    assert res.stderr.strip() == f"error: {tmp_path / 'nope'}: no such run folder"
    (run_copy / "manifest.json").write_text("{not json")
    np.savez_compressed(run_copy / "embeddings.npz", latents_source=np.zeros((3, 2)))
    with pytest.raises(RunFolderError, match=r"manifest\.json cannot be read"):
        load_run(run_copy)
    (run_copy / "manifest.json").write_text("{}")
    with pytest.raises(RunFolderError, match=r"embeddings\.npz cannot be read: it has no"):
        load_run(run_copy)


def test_time_stamps_that_do_not_fit_the_predictions_are_an_error(run_copy: Path) -> None:
    with np.load(run_copy / "embeddings.npz") as npz:
        emb = {k: npz[k] for k in npz.files}
    rid = load_run(run_copy).recordings[0]
    n = len(emb[f"time/{rid}"])
    emb[f"time/{rid}"] = emb[f"time/{rid}"][:-1]
    np.savez_compressed(run_copy / "embeddings.npz", **emb)
    with pytest.raises(RunFolderError) as err:
        load_run(run_copy)
    assert str(err.value) == (
        f"{run_copy / 'embeddings.npz'} cannot be read: time/{rid} has {n - 1} rows, "
        f"the predictions of target-only {n}"
    )


def test_report_lists_each_rows_diagnostics(rendered: Path) -> None:
    saved = json.loads((rendered / "results.json").read_text(encoding="utf-8"))["diagnostics"]
    assert set(saved) == {AE_JOINT_HEAD, AE_SOURCE_HEAD}
    md = (rendered / "report.md").read_text(encoding="utf-8")
    for model, stats in saved.items():
        assert f"| {model}: alpha | {stats['alpha']:.4f} |" in md


def test_folders_with_probe_alphas_still_report_them(run_copy: Path) -> None:
    """Run folders written before rows reported diagnostics kept the probes' α apart."""
    path = run_copy / "results.json"
    payload = json.loads(path.read_text(encoding="utf-8"))
    del payload["diagnostics"]
    payload["probe_alphas"] = {AE_JOINT_HEAD: 0.25, AE_SOURCE_HEAD: 4.0}
    path.write_text(json.dumps(payload), encoding="utf-8")
    assert load_run(run_copy).diagnostics == {
        AE_JOINT_HEAD: {"alpha": 0.25},
        AE_SOURCE_HEAD: {"alpha": 4.0},
    }
    render_report(run_copy)
    md = (run_copy / "report.md").read_text(encoding="utf-8")
    assert f"| {AE_JOINT_HEAD}: alpha | 0.2500 |" in md
    assert f"| {AE_SOURCE_HEAD}: alpha | 4.0000 |" in md


def test_a_run_without_the_autoencoder_draws_the_inputs_only(toy_data, tmp_path: Path) -> None:
    rows = [r for r in PAPER_ROWS if r.name == SOURCE_ONLY]
    cfg = ExperimentConfig(train=TrainConfig(epochs=1, batch_size=128))
    out = write_run(run_experiment(cfg, data=toy_data, rows=rows), tmp_path / "run")
    run = load_run(out)
    assert "latents_source" not in run.embeddings
    panels = alignment_panels(run.embeddings)
    assert [p.label for p in panels] == ["before alignment: input windows (standardised)"]
    assert sorted(p.stem for p in (out / "plots").glob("*.png")) == sorted(_plot_names(out))
    md = (out / "report.md").read_text(encoding="utf-8")
    assert "the run trained no autoencoder, so there are no latents" in md


def _tamper_json(run_dir: Path, change) -> None:
    path = run_dir / "results.json"
    payload = json.loads(path.read_text(encoding="utf-8"))
    change(payload)
    path.write_text(json.dumps(payload), encoding="utf-8")


def _drop(key: str):
    return lambda payload: payload.pop(key)


def _set(key: str, value: object):
    return lambda payload: payload.__setitem__(key, value)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (_drop("histories"), "it has no key 'histories'"),
        (_drop("per_recording"), "it has no key 'per_recording'"),
        (_set("histories", [1, 2]), "'histories' must map each model to its loss terms"),
        (
            _set("histories", {"target-only": {"loss": ["x"]}}),
            "'histories.target-only.loss' must be a list of numbers",
        ),
        (_set("per_recording", {"a": 1}), "'per_recording' must be a list of rows"),
        (
            _set("per_recording", [{"model": "target-only"}]),
            "'per_recording[0]' has no key 'recording'",
        ),
        (
            _set("diagnostics", {"target-only": 3}),
            "'diagnostics.target-only' must map names to numbers",
        ),
    ],
)
def test_a_tampered_results_json_is_refused_with_the_key(run_copy: Path, change, message) -> None:
    _tamper_json(run_copy, change)
    res = runner.invoke(app, ["report", str(run_copy)])
    assert res.exit_code == 1
    assert res.stderr == (
        f"error: {run_copy / 'results.json'} cannot be read: {message}; "
        "write the run folder again with dadyn run --force\n"
    )


@pytest.mark.parametrize(
    ("column", "value", "message"),
    [
        ("rmse_vx", None, "it has no column 'rmse_vx'"),
        ("model", None, "it has no column 'model'"),
        ("mae_wz", "abc", "column 'mae_wz', row 1: 'abc' is not a number"),
    ],
)
def test_a_tampered_results_csv_is_refused_with_the_column(
    run_copy: Path, column: str, value: str | None, message: str
) -> None:
    import pandas as pd

    path = run_copy / "results.csv"
    table = pd.read_csv(path)
    if value is None:
        table = table.drop(columns=[column])
    else:
        table[column] = table[column].astype(object)
        table.loc[1, column] = value
    table.to_csv(path, index=False)
    res = runner.invoke(app, ["report", str(run_copy)])
    assert res.exit_code == 1
    assert res.stderr == (
        f"error: {path} cannot be read: {message}; "
        "write the run folder again with dadyn run --force\n"
    )
