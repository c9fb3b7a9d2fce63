"""Several source robots in one run: per-robot scalings and decoders, pooled training."""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch
from torch.nn import functional as F
from typer.testing import CliRunner

from dadyn.config_file import ConfigFileError, experiment_config
from dadyn.data.dataset import RobotRecordings, TransferDataset, build_dataset
from dadyn.data.features import features
from dadyn.data.io import write_recording
from dadyn.data.recording import Recording
from dadyn.errors import DadynError
from dadyn.experiment import ExperimentConfig, resolve_config, run_experiment
from dadyn.experiment.baseline_rows import MEAN, MeanRow
from dadyn.experiment.context import RowContext
from dadyn.experiment.rows import AE_SOURCE_HEAD, PAPER_ROWS
from dadyn.experiment.run import label_scales, load_dataset, robot_names
from dadyn.experiment.run_name import default_run_name
from dadyn.folder_robot import descriptor_to_toml
from dadyn.models.autoencoder import Autoencoder
from dadyn.models.cnn import CnnEncoder
from dadyn.progress import NullReporter
from dadyn.registry import registry
from dadyn.train import TrainConfig, autoencoder_losses, train_autoencoder
from dadyn_aligners.mmd import MmdAligner
from dadyn_ucat import UCAT_DESCRIPTOR
from tests.method.toy import toy_cli_args, toy_robot_recordings

FAST = {"train": {"epochs": 1, "batch_size": 128}}

ONE_SOURCE_KEYS = [
    "source",
    "target",
    "encoder",
    "baseline_encoder",
    "aligner",
    "probe",
    "window",
    "scaler",
    "train",
    "hidden",
    "head",
    "calibration",
    "calibration_level",
    "target_labels",
    "rows",
    "seed",
]
"""A one-source config's keys, in order, as every config before ``extra_sources`` had them."""


@pytest.fixture(scope="module")
def third_recordings() -> list[Recording]:
    """A third toy robot, between the other two in gain."""
    return toy_robot_recordings("toycat", gain=1.5, seed=3)


@pytest.fixture(scope="module")
def third_folder(tmp_path_factory: pytest.TempPathFactory, third_recordings) -> Path:
    """The third toy robot as a data folder (robot.toml with U-CAT's body, its recordings)."""
    folder = tmp_path_factory.mktemp("labs") / "toycat"
    folder.mkdir()
    descriptor = UCAT_DESCRIPTOR.model_copy(update={"name": "toycat"})
    (folder / "robot.toml").write_text(descriptor_to_toml(descriptor))
    for r in third_recordings:
        write_recording(r, folder / f"{r.recording_id}.parquet")
    return folder


def _config(data_dirs: tuple[Path, Path], third: Path, **more: Any) -> ExperimentConfig:
    """Sources ucat (toy data) and the toy folder robot, target microcat (toy data)."""
    return resolve_config(
        ExperimentConfig.model_validate(
            {
                "source": {"name": "ucat", "params": {"data_dir": str(data_dirs[0])}},
                "extra_sources": [{"name": str(third)}],
                "target": {"name": "microcat", "params": {"data_dir": str(data_dirs[1])}},
                **FAST,
                **more,
            }
        )
    )


@pytest.fixture(scope="module")
def two_sources(data_dirs, third_folder) -> tuple[ExperimentConfig, TransferDataset]:
    cfg = _config(data_dirs, third_folder)
    return cfg, load_dataset(cfg)


def _train_features(recordings: list[Recording]) -> np.ndarray:
    return np.concatenate([features(r.table) for r in recordings if r.meta.split == "train"])


def test_each_source_is_its_own_domain_scaled_by_its_own_data(
    two_sources, toy_recordings, third_recordings
) -> None:
    _, data = two_sources
    assert [d.robot for d in data.domains] == ["ucat", "microcat", "toycat"]
    assert [d.domain for d in data.domains] == [0, 1, 2]
    assert [ws.domain for d in data.domains for ws in d.splits.values()] == [0] * 3 + [1] * 3 + [
        2
    ] * 3
    for dom, recs in zip(data.domains, (*toy_recordings, third_recordings), strict=True):
        x = _train_features(recs)
        np.testing.assert_allclose(dom.scaling.offset, x.mean(axis=0), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(dom.scaling.scale, x.std(axis=0), rtol=1e-12)
    # the windows of the third robot are its own features through its own scaling
    raw = features(next(r for r in third_recordings if r.recording_id == "train-000").table)
    first = data.extra_sources[0].splits["train"].samples[: len(raw)].numpy()
    expected = (raw - data.extra_sources[0].scaling.offset) / data.extra_sources[0].scaling.scale
    np.testing.assert_allclose(first, expected.astype(np.float32), rtol=1e-6, atol=1e-6)


def test_similarity_per_robot_fits_each_source_as_if_alone(
    toy_recordings, third_recordings, toy_descriptors
) -> None:
    src, tgt = toy_recordings
    scaler = registry("scalers").create("similarity", {"standardise": "per-robot"})
    third = RobotRecordings("toycat", third_recordings, toy_descriptors[0])
    both = build_dataset(
        src,
        tgt,
        scaler=scaler,
        source_name="ucat",
        target_name="microcat",
        descriptors=toy_descriptors,
        extra_sources=[third],
    )
    alone = build_dataset(
        third_recordings,
        tgt,
        scaler=scaler,
        source_name="toycat",
        target_name="microcat",
        descriptors=toy_descriptors,
    )
    first = build_dataset(
        src,
        tgt,
        scaler=scaler,
        source_name="ucat",
        target_name="microcat",
        descriptors=toy_descriptors,
    )
    assert both.extra_sources[0].scaling.equals(alone.source.scaling)
    assert both.source.scaling.equals(first.source.scaling)
    assert both.target.scaling.equals(first.target.scaling)
    assert not np.allclose(
        both.extra_sources[0].scaling.label_scale, both.source.scaling.label_scale
    )


@pytest.mark.parametrize("scaler", ["pooled", "source"])
def test_a_scaler_that_scales_the_target_by_the_source_is_refused(
    toy_recordings, third_recordings, scaler: str
) -> None:
    src, tgt = toy_recordings
    with pytest.raises(DadynError, match=f"scaler '{scaler}' scales the target 'microcat' by") as e:
        build_dataset(
            src,
            tgt,
            scaler=scaler,
            source_name="ucat",
            target_name="microcat",
            extra_sources=[RobotRecordings("toycat", third_recordings)],
        )
    assert "\n" not in str(e.value) and "--scaler zscore" in str(e.value)


def test_a_source_with_other_features_is_refused(toy_recordings, third_recordings) -> None:
    src, tgt = toy_recordings
    fewer = [
        Recording(meta=r.meta, table=r.table.drop(columns=["fin4_amp", "fin4_offset"]))
        for r in third_recordings
    ]
    with pytest.raises(DadynError, match="robots 'toycat' and 'microcat' have different feature"):
        build_dataset(
            src, tgt, target_name="microcat", extra_sources=[RobotRecordings("toycat", fewer)]
        )


def test_autoencoder_losses_decode_each_robot_by_its_own_decoder() -> None:
    torch.manual_seed(0)
    model = Autoencoder(
        CnnEncoder(CnnEncoder.Config(), n_features=4, window=8),
        n_domains=3,
        window=8,
        n_features=4,
        action_dim=2,
    )
    aligner = MmdAligner(latent_dim=model.encoder.latent_dim)
    x, x_next, a = torch.randn(10, 8, 4), torch.randn(10, 8, 4), torch.randn(10, 2)
    terms = autoencoder_losses(model, aligner, x, x_next, a, [3, 2], TrainConfig())
    z = model.encoder(x)
    by_hand = (
        F.mse_loss(model.decoders[0](z[:3]), x[:3])
        + F.mse_loss(model.decoders[2](z[3:5]), x[3:5])
        + F.mse_loss(model.decoders[1](z[5:]), x[5:])
    ) / 3
    torch.testing.assert_close(terms.recon, by_hand)
    torch.testing.assert_close(terms.align, aligner(z[:5], z[5:]))
    one = autoencoder_losses(model, aligner, x, x_next, a, 5, TrainConfig())
    two_halves = 0.5 * (
        F.mse_loss(model.decoders[0](z[:5]), x[:5]) + F.mse_loss(model.decoders[1](z[5:]), x[5:])
    )
    assert torch.equal(one.recon, two_halves)


def _autoencoder(data: TransferDataset, n_domains: int) -> Autoencoder:
    torch.manual_seed(0)
    return Autoencoder(
        CnnEncoder(CnnEncoder.Config(), n_features=data.n_features, window=data.window.length),
        n_domains=n_domains,
        window=data.window.length,
        n_features=data.n_features,
        action_dim=data.action_dim,
    )


def test_one_source_given_as_a_list_trains_as_before(toy_data) -> None:
    cfg = TrainConfig(epochs=1, batch_size=128)
    src, tgt = toy_data.source.splits["train"], toy_data.target.splits["train"]
    models = []
    for source in (src, [src]):
        model = _autoencoder(toy_data, 2)
        train_autoencoder(
            model, MmdAligner(latent_dim=model.encoder.latent_dim), source, tgt, cfg, seed=0
        )
        models.append(model.state_dict())
    assert all(torch.equal(models[0][k], models[1][k]) for k in models[0])


def test_a_two_source_run_trains_every_source_and_decoder(two_sources, third_recordings) -> None:
    cfg, data = two_sources
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = run_experiment(cfg, data=data, rows=[*PAPER_ROWS, MeanRow(MEAN, ("source",))])
    assert list(res.table["model"]) == [*(r.name for r in PAPER_ROWS), MEAN]
    assert np.isfinite(res.table["rmse_vx"]).all()
    decoders = {k.split(".")[1] for k in res.weights["autoencoder"] if k.startswith("decoders.")}
    assert decoders == {"0", "1", "2"}
    assert set(res.dataset_summary) >= {"ucat", "microcat", "toycat"}
    saved = res.dataset_summary["scaling"]["extra_sources"]
    assert [s["offset"] for s in saved] == [data.extra_sources[0].scaling.offset.tolist()]
    # the source's mean label is over both sources' labelled training windows, counted from
    # the recordings: the label at each window's last sample
    win = cfg.window
    labels = []
    for recs in (_train_recordings(cfg), third_recordings):
        for r in (r for r in recs if r.meta.split == "train"):
            n = len(r.table)
            ends = np.arange(0, n - win.length - win.horizon + 1, win.stride) + win.length - 1
            y = r.table[["vx", "vy", "wz"]].to_numpy()[ends]
            labels.append(y[np.isfinite(y).all(axis=1)])
    mean = np.concatenate(labels).mean(axis=0)
    got = [res.diagnostics[MEAN][f"mean_{c}"] for c in ("vx", "vy", "wz")]
    np.testing.assert_allclose(got, mean, rtol=1e-5)


def _train_recordings(cfg: ExperimentConfig) -> list[Recording]:
    """The first source's recordings, read as the run reads them."""
    from dadyn.folder_robot import resolve_robot

    return resolve_robot(cfg.source.name, cfg.source.params).recordings()


def test_label_free_rows_see_every_source_and_the_probe_their_latents(two_sources) -> None:
    cfg, data = two_sources
    ctx = RowContext(cfg, data, NullReporter(), label_scales(data))
    sets = ctx.windows(("source", "target"), "train")
    assert [ws.domain for ws in sets] == [0, 2, 1]
    n = [len(ws.labelled()) for ws in sets]
    assert ctx.labelled("source", "train") == n[0] + n[1]
    z, y = ctx.latents("source", "train")
    assert z.shape[0] == y.shape[0] == n[0] + n[1]
    assert len(ctx.autoencoder().model.decoders) == 3
    probe = next(r for r in PAPER_ROWS if r.name == AE_SOURCE_HEAD)
    assert probe.trains_on == ("source",)


def test_config_round_trips_and_one_source_dumps_as_before(data_dirs, third_folder) -> None:
    cfg = _config(data_dirs, third_folder)
    dumped = cfg.model_dump(mode="json")
    assert dumped["extra_sources"] == [{"name": str(third_folder), "params": {"recordings": "."}}]
    again = ExperimentConfig.model_validate(json.loads(json.dumps(dumped)))
    assert again == cfg and resolve_config(again) == cfg
    assert cfg.sources == [cfg.source, *cfg.extra_sources]
    one = ExperimentConfig()
    assert list(one.model_dump()) == ONE_SOURCE_KEYS
    assert list(json.loads(one.model_dump_json())) == ONE_SOURCE_KEYS
    assert ExperimentConfig.model_validate(one.model_dump(mode="json")) == one


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (
            [{"name": "ucat"}],
            "extra_sources.0 ('ucat') is the robot source already names: give each source "
            "robot once",
        ),
        (
            [{"name": "twin:microcat"}, {"name": "twin:microcat"}],
            "extra_sources.1 ('twin:microcat') is the robot extra_sources.0 already names",
        ),
        ([{"name": "microcat"}], "extra_sources.0 ('microcat') is the target robot: with several"),
        ([{"name": "ucat", "params": {"scale": 2.0}}, {"name": "nosuchbot"}], "nosuchbot"),
    ],
)
def test_bad_sources_are_refused_in_one_line(extra: list[dict], message: str) -> None:
    with pytest.raises(DadynError) as e:
        experiment_config(None, {"extra_sources": extra})
    assert message in str(e.value)
    assert "\n" not in str(e.value)


def test_sources_alike_once_their_defaults_are_filled_in_are_refused() -> None:
    cfg = ExperimentConfig.model_validate(
        {"extra_sources": [{"name": "ucat", "params": {"seed": 0}}]}
    )
    with pytest.raises(DadynError, match=r"^invalid experiment config: extra_sources.0 \('ucat'\)"):
        resolve_config(cfg)


def test_the_source_may_not_be_the_target_once_there_are_several() -> None:
    with pytest.raises(ConfigFileError, match=r"source \('microcat'\) is the target robot"):
        experiment_config(None, {"source.name": "microcat", "extra_sources": [{"name": "ucat"}]})
    assert experiment_config(None, {"source.name": "microcat"}).source.name == "microcat"


def test_the_run_folder_names_every_source(data_dirs, third_folder) -> None:
    cfg = _config(data_dirs, third_folder)
    sources, target = robot_names(cfg)
    assert (sources, target) == (["ucat", "toycat"], "microcat")
    name = default_run_name(cfg, sources, target)
    assert name.startswith("ucat+toycat-to-microcat-mmd-cnn-seed0-")
    one = resolve_config(cfg.model_copy(update={"extra_sources": []}))
    assert default_run_name(one, "ucat", "microcat").startswith("ucat-to-microcat-mmd-cnn-seed0-")
    with pytest.raises(ValueError, match="2 source robot"):
        default_run_name(cfg, "ucat", "microcat")


@pytest.mark.slow
def test_dadyn_run_with_two_sources_then_export(data_dirs, third_folder, tmp_path: Path) -> None:
    from dadyn.cli import app

    runner = CliRunner()
    out = tmp_path / "run"
    args = ["run", *toy_cli_args(data_dirs, out), "--source", str(third_folder)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "ucat+toycat → microcat" in result.output
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["config"]["source"]["name"] == "ucat"
    assert [s["name"] for s in manifest["config"]["extra_sources"]] == [str(third_folder)]
    assert manifest["plugins"]["extra_sources.0"]["name"] == str(third_folder)
    assert f"ucat + {third_folder} → microcat" in (out / "report.html").read_text()
    scaling = json.loads((out / "results.json").read_text())["dataset"]["scaling"]
    assert len(scaling["extra_sources"]) == 1
    onnx = tmp_path / "head.onnx"
    result = runner.invoke(app, ["export", str(out), "--model", AE_SOURCE_HEAD, "--out", str(onnx)])
    assert result.exit_code == 0, result.output
    assert onnx.exists()


def test_each_source_flag_overrides_and_cache_reach_every_source(tmp_path: Path) -> None:
    from dadyn.cli.options import flag_values

    flags = flag_values("source", ["ucat", "microcat"])
    assert flags == {"source.name": "ucat", "extra_sources": [{"name": "microcat"}]}
    assert flag_values("source", ["ucat"]) == {"source.name": "ucat", "extra_sources": []}
    assert flag_values("source", None) == {"source.name": None}
    cfg = experiment_config(
        None,
        {**flags, "target.name": "twin:ucat"},
        ["robots.microcat.minutes=3"],
        cache_dir=tmp_path,
    )
    assert cfg.extra_sources[0].params["minutes"] == 3
    assert {c.params["cache_dir"] for c in [*cfg.sources, cfg.target]} == {str(tmp_path)}
