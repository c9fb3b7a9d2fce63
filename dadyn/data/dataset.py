"""The transfer dataset: both robots' recordings split, scaled and cut into windows.

Splits follow the recordings' split hints, never single windows (windows of one run overlap).
A scaler plugin (:mod:`dadyn.data.scaler`, by default ``zscore``: each robot standardised by
its own training statistics) is fitted on the training recordings' features only and gives
each robot its feature map and label divisor.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from dadyn.data.features import action_slice, feature_names, features, labels
from dadyn.data.recording import Recording, Split
from dadyn.data.scaler import Scaler, ScalerInput, Scaling
from dadyn.data.schema import POSE_COLUMNS, REFERENCE_COLUMNS, TRUTH_COLUMNS, count_fins
from dadyn.data.windows import WindowConfig, WindowSet, make_window_set
from dadyn.errors import DadynError
from dadyn.robot import RobotDescriptor

SPLITS: tuple[Split, ...] = ("train", "val", "test")


@dataclass
class DomainData:
    """One robot's windows per split (features scaled) and its fitted scaling, whose label
    divisor the heads' labels are divided by."""

    robot: str
    domain: int
    splits: dict[str, WindowSet]
    scaling: Scaling
    feature_names: list[str]
    tracks: dict[str, pd.DataFrame] = field(default_factory=dict)
    """Each test recording with camera poses → its ``time``, IMU ``yaw`` and ``pose_*``
    columns (and ``true_*`` where recorded): what dead reckoning needs."""


@dataclass
class TransferDataset:
    """Source (domain 0) and target (domain 1) data, ready for training."""

    source: DomainData
    target: DomainData
    window: WindowConfig
    scaler: str = "zscore"
    """The scaler plugin that fitted both robots' scalings."""

    @property
    def n_features(self) -> int:
        return len(self.source.feature_names)

    @property
    def action_dim(self) -> int:
        return self.source.splits["train"].action_dim


def _track_columns(recording: Recording) -> pd.DataFrame | None:
    """The columns of ``recording`` a dead-reckoned track is drawn from: ``time``, ``yaw``,
    the camera poses, the simulator's true velocity where all three are recorded, and
    ``gyro_y``, ``gyro_z``, ``roll``, ``pitch`` and ``pressure`` (what the fused-odometry
    filter propagates and updates with) where recorded; None without a heading or poses."""
    cols = recording.table.columns
    need = ["time", "yaw", *POSE_COLUMNS]
    if not all(c in cols for c in need):
        return None
    truth = list(TRUTH_COLUMNS) if all(c in cols for c in TRUTH_COLUMNS) else []
    filter_inputs = [c for c in ("gyro_y", "gyro_z", "roll", "pitch", "pressure") if c in cols]
    # in the order tracks.npz reads them back (dadyn.report.saved: the rest alphabetically)
    extra = sorted(truth + filter_inputs)
    return recording.table[need + extra].reset_index(drop=True).copy()


def _references(recordings: list[Recording]) -> dict[str, list[np.ndarray]]:
    """Each yardstick that at least one of ``recordings`` carries (any of its columns: a DVL
    gives vx and vy, not wz) → its values per recording, NaN where a recording lacks it."""
    out: dict[str, list[np.ndarray]] = {}
    for name, columns in REFERENCE_COLUMNS.items():
        if any(set(columns) & set(r.table.columns) for r in recordings):
            out[name] = [labels(r.table, columns) for r in recordings]
    return out


def _by_split(recordings: list[Recording], robot: str) -> dict[str, list[Recording]]:
    out: dict[str, list[Recording]] = {s: [] for s in SPLITS}
    for rec in recordings:
        if rec.meta.split is None:
            raise DadynError(
                f"robot {robot!r}: recording {rec.recording_id!r} has no split hint "
                "(train/val/test) in its sidecar"
            )
        out[rec.meta.split].append(rec)
    missing = [s for s in SPLITS if not out[s]]
    if missing:
        raise DadynError(f"robot {robot!r} has no {'/'.join(missing)} recording(s)")
    return out


def _scalings(
    scaler: Scaler | str,
    feats: dict[int, dict[str, list[np.ndarray]]],
    groups: dict[int, dict[str, list[Recording]]],
    names: dict[int, str],
    f_names: list[str],
    descriptors: tuple[RobotDescriptor, RobotDescriptor] | None,
) -> tuple[str, dict[int, Scaling]]:
    if isinstance(scaler, str):
        from dadyn.registry import registry

        scaler = registry("scalers").create(scaler)
    inputs = [
        ScalerInput(
            names[d],
            tuple(f_names),
            {r.recording_id: x for r, x in zip(groups[d]["train"], feats[d]["train"], strict=True)},
            None if descriptors is None else descriptors[d],
        )
        for d in (0, 1)
    ]
    src, tgt = scaler.fit(inputs[0], inputs[1])
    for d, fitted in enumerate((src, tgt)):
        if fitted.n_features != len(f_names):
            raise DadynError(
                f"scaler {scaler.name!r} gave robot {names[d]!r} a scaling of "
                f"{fitted.n_features} features, expected {len(f_names)}"
            )
    return scaler.name, {0: src, 1: tgt}


def build_dataset(
    source: list[Recording],
    target: list[Recording],
    *,
    window: WindowConfig | None = None,
    scaler: Scaler | str = "zscore",
    source_name: str = "source",
    target_name: str = "target",
    descriptors: tuple[RobotDescriptor, RobotDescriptor] | None = None,
) -> TransferDataset:
    """Split, scale (a ``scaler`` plugin or its name, fitted on the training recordings'
    features only) and window both robots' recordings.

    ``descriptors`` (source, target) are handed to the scaler (``similarity`` needs them).
    """
    window = window or WindowConfig()
    groups = {0: _by_split(source, source_name), 1: _by_split(target, target_name)}
    names = {0: source_name, 1: target_name}
    fins = {
        d: {count_fins(r.table.columns) for rs in g.values() for r in rs} for d, g in groups.items()
    }
    for d, counts in fins.items():
        if len(counts) != 1:
            raise DadynError(f"robot {names[d]!r}: recordings disagree on fin count {counts}")
    n_src, n_tgt = fins[0].pop(), fins[1].pop()
    per_fin = {
        d: {"fin_freq" not in r.table.columns for rs in g.values() for r in rs}
        for d, g in groups.items()
    }
    f_src = feature_names(n_src, per_fin_freq=per_fin[0].pop())
    f_tgt = feature_names(n_tgt, per_fin_freq=per_fin[1].pop())
    if f_src != f_tgt:
        only_src = sorted(set(f_src) - set(f_tgt))
        only_tgt = sorted(set(f_tgt) - set(f_src))
        raise DadynError(
            f"robots {source_name!r} and {target_name!r} have different feature sets: "
            f"only {source_name}: {only_src}; only {target_name}: {only_tgt}. "
            "Map them onto one fin layout first."
        )
    feats = {d: {s: [features(r.table) for r in g[s]] for s in SPLITS} for d, g in groups.items()}
    scaler_name, scalings = _scalings(scaler, feats, groups, names, f_src, descriptors)
    acts = action_slice(n_src)
    domains: dict[int, DomainData] = {}
    for d in (0, 1):
        splits = {
            s: make_window_set(
                [scalings[d].features(f).astype(np.float32) for f in feats[d][s]],
                [labels(r.table) for r in groups[d][s]],
                [r.recording_id for r in groups[d][s]],
                action_columns=acts,
                domain=d,
                config=window,
                times=[r.table["time"].to_numpy(np.float64) for r in groups[d][s]],
                references=_references(groups[d][s]),
            )
            for s in SPLITS
        }
        tracks = {r.recording_id: _track_columns(r) for r in groups[d]["test"]}
        kept = {rid: t for rid, t in tracks.items() if t is not None}
        domains[d] = DomainData(names[d], d, splits, scalings[d], f_src, kept)
    return TransferDataset(domains[0], domains[1], window, scaler_name)
