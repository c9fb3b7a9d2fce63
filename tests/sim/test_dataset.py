"""Simulated datasets: the plan, writing, parallel workers and the on-disk cache."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from dadyn.data.io import read_recording_folder
from dadyn.sim import dataset as ds
from dadyn.sim import plan as sim_plan

from .helpers import ROBOTS

MICRO = ROBOTS["microcat"]


@pytest.fixture
def short(monkeypatch: pytest.MonkeyPatch) -> None:
    """Validation and test recordings of a few seconds, so datasets build in a moment."""
    monkeypatch.setattr(sim_plan, "DEFAULT_SPLITS", sim_plan.SplitMinutes(val=0.1, test=0.1))


def test_plan() -> None:
    plan = ds.dataset_plan(20.0, 0, robot="microcat")
    ids = [p.recording_id for p in plan]
    assert ids == [f"train-{i:03d}" for i in range(4)] + ["val-000"] + [
        f"test-{i:03d}" for i in range(3)
    ]
    assert [p.minutes for p in plan] == [5.0] * 4 + [3.0] + [4.0] * 3
    assert len({p.program_seed for p in plan}) == len({p.seed for p in plan}) == len(plan)
    assert all(p.scenario == "mixed" for p in plan)
    longer = ds.dataset_plan(30.0, 0, robot="microcat")
    assert longer[-4:] == plan[-4:]
    assert ds.dataset_plan(20.0, 1, robot="microcat")[0].program_seed != plan[0].program_seed
    assert ds.dataset_plan(20.0, 0, robot="ucat")[0].program_seed != plan[0].program_seed


def test_simulate_dataset_writes_canonical_recordings(tmp_path: Path, short: None) -> None:
    descriptor, hydro = MICRO
    paths = ds.simulate_dataset(descriptor, hydro, minutes=0.2, seed=1, out_dir=tmp_path, workers=1)
    assert [p.name for p in paths] == [
        "train-000.parquet",
        "val-000.parquet",
        "test-000.parquet",
        "test-001.parquet",
        "test-002.parquet",
    ]
    assert (tmp_path / ds.MANIFEST).is_file()
    recs = read_recording_folder(tmp_path, descriptor=descriptor)
    assert {r.recording_id: r.meta.split for r in recs} == {
        "test-000": "test",
        "test-001": "test",
        "test-002": "test",
        "train-000": "train",
        "val-000": "val",
    }
    assert recs[3].duration == pytest.approx(12.0)
    with pytest.raises(FileExistsError, match="pass --force"):
        ds.simulate_dataset(descriptor, hydro, minutes=0.2, seed=1, out_dir=tmp_path, workers=1)
    ds.simulate_dataset(
        descriptor, hydro, minutes=0.2, seed=2, out_dir=tmp_path, workers=1, force=True
    )
    assert (
        read_recording_folder(tmp_path)[0].meta.provenance["program_seed"]
        != (recs[0].meta.provenance["program_seed"])
    )


@pytest.mark.slow
def test_parallel_workers_give_the_serial_result(tmp_path: Path) -> None:
    descriptor, hydro = MICRO
    a = ds.simulate_dataset(
        descriptor, hydro, minutes=0.1, seed=5, out_dir=tmp_path / "a", workers=2
    )
    b = ds.simulate_dataset(
        descriptor, hydro, minutes=0.1, seed=5, out_dir=tmp_path / "b", workers=1
    )
    for pa, pb in zip(a, b, strict=True):
        pd.testing.assert_frame_equal(pd.read_parquet(pa), pd.read_parquet(pb))


def test_default_dataset_is_cached(
    tmp_path: Path, short: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    descriptor, hydro = MICRO
    first = ds.default_dataset(descriptor, hydro, seed=0, minutes=0.1, cache_dir=tmp_path)
    folders = sorted(p.name for p in tmp_path.iterdir())
    key = ds.dataset_key(descriptor, hydro, minutes=0.1, seed=0)
    assert folders == [f"microcat-{key}"]

    def no_build(*args: object, **kwargs: object) -> None:
        raise AssertionError("the cached dataset should have been reused")

    monkeypatch.setattr(ds, "_build", no_build)
    again = ds.default_dataset(descriptor, hydro, seed=0, minutes=0.1, cache_dir=tmp_path)
    assert [r.recording_id for r in again] == [r.recording_id for r in first]
    pd.testing.assert_frame_equal(again[0].table, first[0].table)
    assert ds.dataset_key(descriptor, hydro, minutes=0.1, seed=1) != key
    other = hydro.model_copy(update={"bg": 0.009})
    assert ds.dataset_key(descriptor, other, minutes=0.1, seed=0) != key


def test_a_half_written_cache_is_never_used(tmp_path: Path, short: None) -> None:
    descriptor, hydro = MICRO
    key = ds.dataset_key(descriptor, hydro, minutes=0.1, seed=0)
    broken = tmp_path / f"microcat-{key}"
    broken.mkdir()
    (broken / "train-000.parquet").write_bytes(b"truncated")
    with pytest.warns(ds.CacheWarning, match="dataset.json is missing; simulating the dataset"):
        recs = ds.default_dataset(descriptor, hydro, seed=0, minutes=0.1, cache_dir=tmp_path)
    assert len(recs) == 5
    assert (broken / ds.MANIFEST).is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == [broken.name]


def test_cache_root_follows_the_environment(
    tmp_path: Path, short: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv(ds.CACHE_ENV, str(tmp_path))
    assert ds.cache_root() == tmp_path / "sim"
    descriptor, hydro = MICRO
    ds.default_dataset(descriptor, hydro, seed=0, minutes=0.1)
    assert len(list((tmp_path / "sim").glob("microcat-*"))) == 1
    monkeypatch.delenv(ds.CACHE_ENV)
    assert ds.cache_root() == Path.home() / ".cache" / "dadyn" / "sim"
