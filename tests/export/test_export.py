"""Export end to end: parity with the run's own predictions, refused rows and files."""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch
from typer.testing import CliRunner

from dadyn.cli import app
from dadyn.data.io import read_recording
from dadyn.export import Estimator, ExportError, NotAnExportError, export_row
from dadyn.export.metadata import ONNX_OPSET, UncheckedExportWarning, config_hash, sidecar_of
from dadyn.report.saved import load_run

pytestmark = pytest.mark.slow

ROWS = ("AE source head", "source-only")
FORMATS = ("onnx", "torchscript")


def _test_samples(data_dirs, rid: str) -> pd.DataFrame:
    return read_recording(data_dirs[1] / f"{rid}.parquet").table


@pytest.mark.parametrize("fmt", FORMATS)
@pytest.mark.parametrize("row", ROWS)
def test_export_predicts_what_the_run_predicted(exported, run_dir, data_dirs, row, fmt) -> None:
    run = load_run(run_dir)
    est = Estimator.load(exported[(row, fmt)])
    for rid in run.recordings:
        table = _test_samples(data_dirs, rid)
        out = est.estimate(table[est.columns].to_numpy())
        at = np.searchsorted(table["time"].to_numpy(), run.time(rid))
        np.testing.assert_allclose(out[at], run.predictions[row][rid], atol=1e-5, rtol=0)


@pytest.mark.parametrize("row", ROWS)
def test_onnx_and_torchscript_agree(exported, data_dirs, row) -> None:
    table = _test_samples(data_dirs, "test-000")
    samples = table[_cols(exported, row)].to_numpy()
    outs = [Estimator.load(exported[(row, f)]).estimate(samples) for f in FORMATS]
    assert np.isfinite(outs[0][49:]).all()
    assert float(np.nanmax(np.abs(outs[0] - outs[1]))) <= 1e-5


def _cols(exported, row: str) -> list[str]:
    meta = json.loads(sidecar_of(exported[(row, "onnx")]).read_text())
    return meta["input_columns"]


def test_metadata_describes_the_run(exported, run_dir) -> None:
    meta = json.loads(sidecar_of(exported[("AE source head", "onnx")]).read_text())
    manifest = json.loads((run_dir / "manifest.json").read_text())
    assert meta["run_config_hash"] == config_hash(manifest["config"])
    assert meta["window_length"] == manifest["config"]["window"]["length"] == 50
    assert meta["window_stride"] == manifest["config"]["window"]["stride"] == 5
    assert meta["window_horizon"] == manifest["config"]["window"]["horizon"] == 10
    assert meta["sample_rate"] == 50.0
    assert meta["robot"] == "microcat"
    assert meta["opset"] == ONNX_OPSET
    assert "yaw" not in meta["input_columns"] and "time" not in meta["input_columns"]
    assert meta["input_columns"][:2] == ["pressure", "roll"]
    assert dict(zip(meta["input_columns"], meta["input_units"], strict=True))["pressure"] == "Pa"
    assert meta["output_units"] == ["m/s", "m/s", "rad/s"]


def test_exported_onnx_passes_the_checker(exported) -> None:
    import onnx

    proto = onnx.load(str(exported[("AE source head", "onnx")]))
    onnx.checker.check_model(proto, full_check=True)
    assert proto.opset_import[0].version == ONNX_OPSET


def test_unknown_row_is_refused_with_the_known_ones(run_dir, tmp_path) -> None:
    with pytest.raises(ExportError, match=r"no row 'AE sourse head' to export; .*'AE source head'"):
        export_row(run_dir, "AE sourse head", "onnx", tmp_path / "m.onnx")


def test_other_probe_says_which_part_cannot_be_exported(run_dir, tmp_path) -> None:
    from dadyn.models.linear_probe import LinearProbe
    from dadyn.registry import registry

    class Knn(LinearProbe):
        name = "knn-test"

    folder = tmp_path / "run"
    shutil.copytree(run_dir, folder)
    manifest = json.loads((folder / "manifest.json").read_text())
    manifest["config"]["probe"] = {"name": "knn-test", "params": {}}
    (folder / "manifest.json").write_text(json.dumps(manifest))
    with registry("probes").registered(Knn), pytest.raises(ExportError) as err:
        export_row(folder, "AE source head", "onnx", tmp_path / "m.onnx")
    assert str(err.value) == (
        "probe 'knn-test' cannot be exported: only the linear probe (StandardScaler + Ridge) "
        "has a graph form"
    )


def _copy(exported, tmp_path: Path, fmt: str = "onnx") -> Path:
    src = exported[("AE source head", fmt)]
    dst = tmp_path / src.name
    shutil.copy(src, dst)
    shutil.copy(sidecar_of(src), sidecar_of(dst))
    return dst


@pytest.mark.parametrize("fmt", FORMATS)
def test_edited_metadata_is_refused(exported, tmp_path, fmt) -> None:
    path = _copy(exported, tmp_path, fmt)
    side = sidecar_of(path)
    meta = json.loads(side.read_text())
    meta["sample_rate"] = 25.0
    side.write_text(json.dumps(meta))
    with pytest.raises(
        NotAnExportError, match=r"disagrees with the graph .*sample_rate 25.0 ≠ 50.0"
    ):
        Estimator.load(path)


def _vouch(path: Path) -> None:
    """Make the sidecar vouch for ``path``'s current bytes, as if exported so: the checks
    after the hash are reached."""
    side = sidecar_of(path)
    meta = json.loads(side.read_text())
    meta["model_sha256"] = hashlib.sha256(path.read_bytes()).hexdigest()
    side.write_text(json.dumps(meta))


@pytest.mark.parametrize("fmt", FORMATS)
def test_the_sidecar_holds_the_model_files_hash(exported, fmt) -> None:
    path = exported[("AE source head", fmt)]
    meta = json.loads(sidecar_of(path).read_text())
    assert meta["model_sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.mark.parametrize("fmt", FORMATS)
def test_flipped_bytes_inside_the_model_are_refused(exported, tmp_path, data_dirs, fmt) -> None:
    """The hostile trial's case: 4000 bytes flipped inside an exported model, its sidecar
    intact, still loaded and gave vx RMSE 684 m/s."""
    path = _copy(exported, tmp_path, fmt)
    data = bytearray(path.read_bytes())
    middle = len(data) // 2
    for k in range(middle - 2000, middle + 2000):
        data[k] ^= 0xFF
    path.write_bytes(bytes(data))
    want = hashlib.sha256(bytes(data)).hexdigest()[:12]
    with pytest.raises(NotAnExportError) as err:
        Estimator.load(path)
    assert str(err.value) == (
        f"{path} is not the file its sidecar {sidecar_of(path).name} vouches for: its SHA-256 "
        f"is {want}…, the sidecar's model_sha256 "
        f"{json.loads(sidecar_of(path).read_text())['model_sha256'][:12]}… (the file changed "
        "after export); export the run again"
    )
    out = tmp_path / "p.csv"
    args = ["estimate", str(path), "--input", str(data_dirs[1] / "test-000.parquet")]
    res = CliRunner().invoke(app, [*args, "--out", str(out)])
    assert res.exit_code == 1
    assert res.stderr == f"error: {err.value}\n"
    assert not out.exists()


def test_a_sidecar_without_a_hash_loads_with_a_warning(exported, tmp_path) -> None:
    path = _copy(exported, tmp_path)
    side = sidecar_of(path)
    meta = json.loads(side.read_text())
    del meta["model_sha256"]
    side.write_text(json.dumps(meta))
    with pytest.warns(UncheckedExportWarning, match="holds no model_sha256"):
        Estimator.load(path)


def test_a_file_that_is_not_an_export_is_refused(exported, tmp_path) -> None:
    path = _copy(exported, tmp_path)
    path.write_bytes(b"not a model")
    with pytest.raises(NotAnExportError, match="is not the file its sidecar"):
        Estimator.load(path)
    _vouch(path)
    with pytest.raises(NotAnExportError, match="is not a dadyn export: not an ONNX model"):
        Estimator.load(path)
    sidecar_of(path).unlink()
    with pytest.raises(NotAnExportError, match=r"is not a dadyn export: no .*\.onnx\.json beside"):
        Estimator.load(path)


def test_an_onnx_file_without_dadyn_metadata_is_refused(exported, tmp_path) -> None:
    import onnx

    path = _copy(exported, tmp_path)
    proto = onnx.load(str(path))
    del proto.metadata_props[:]
    onnx.save(proto, str(path))
    _vouch(path)
    with pytest.raises(NotAnExportError, match="the graph holds no metadata"):
        Estimator.load(path)


def test_export_refuses_to_overwrite(exported, run_dir) -> None:
    path = exported[("source-only", "onnx")]
    with pytest.raises(FileExistsError, match="pass --force"):
        export_row(run_dir, "source-only", "onnx", path)


def test_weights_that_do_not_fit_the_config_are_named(run_dir, tmp_path) -> None:
    folder = tmp_path / "run"
    shutil.copytree(run_dir, folder)
    weights = torch.load(folder / "weights.pt", weights_only=True)
    weights["source-only"] = {
        k.removeprefix("encoder."): v for k, v in weights["source-only"].items()
    }
    torch.save(weights, folder / "weights.pt")
    with pytest.raises(ExportError) as err:
        export_row(folder, "source-only", "onnx", tmp_path / "m.onnx")
    assert str(err.value).startswith(
        "row 'source-only': the 'source-only' weights in weights.pt do not fit the model the "
        "run's config builds (missing: encoder.conv.bias, encoder.conv.weight"
    )


def test_estimates_at_the_runs_windows_reproduce_its_rmse(exported, run_dir, data_dirs) -> None:
    from dadyn.evaluate import component_metrics

    run = load_run(run_dir)
    est = Estimator.load(exported[("AE source head", "onnx")])
    saved = run.per_recording.set_index(["model", "recording"])
    for rid in run.recordings:
        table = _test_samples(data_dirs, rid)
        out = est.estimate(table[est.columns].to_numpy())
        at = np.searchsorted(table["time"].to_numpy(), run.time(rid))
        got = component_metrics(run.truth(rid), out[at])
        for key in ("rmse_vx", "rmse_vy", "rmse_wz"):
            assert f"{got[key]:.4g}" == f"{saved.loc[('AE source head', rid), key]:.4g}"


def test_an_unreadable_weights_file_is_named(run_dir, tmp_path) -> None:
    folder = tmp_path / "run"
    shutil.copytree(run_dir, folder)
    (folder / "weights.pt").write_bytes(b"garbage")
    with pytest.raises(
        ExportError, match=r"weights.pt cannot be read as torch weights: Weights only load failed"
    ):
        export_row(folder, "source-only", "onnx", tmp_path / "m.onnx")


def test_a_scaling_that_differs_from_the_saved_one_stops_the_export(run_dir, tmp_path) -> None:
    folder = tmp_path / "run"
    shutil.copytree(run_dir, folder)
    results = json.loads((folder / "results.json").read_text())
    saved = results["dataset"]["scaling"]["target"]
    saved["scale"][0] *= 1.0 + 1e-12
    (folder / "results.json").write_text(json.dumps(results))
    with pytest.raises(ExportError) as err:
        export_row(folder, "source-only", "onnx", tmp_path / "m.onnx")
    assert str(err.value) == (
        f"{folder / 'results.json'}: the scaling of the target robot 'microcat' saved by the "
        "run differs from the one fitted again from its recordings: its training recordings have "
        "changed since the run; run it again before exporting"
    )
