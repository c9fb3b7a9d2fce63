"""The transfer dataset: the robots' recordings split, scaled and cut into windows.

Splits follow the recordings' split hints, never single windows (windows of one run overlap).
A scaler plugin (:mod:`dadyn.data.scaler`, by default ``zscore``: each robot standardised by
its own training statistics) is fitted on the training recordings' features only and gives
each robot its feature map and label divisor.

A run may have several source robots: the first is the dataset's ``source`` (domain 0), the
target is domain 1, and each further source (``extra_sources``) is domain 2, 3, ... Each
source keeps its own windows and its own scaling, fitted with the target by the same scaler
(``fit(source_k, target)``), which must scale the target alike for every source.
"""

from __future__ import annotations

from collections.abc import Sequence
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
    """Source (domain 0) and target (domain 1) data, and any further sources (domains 2, 3,
    ...), ready for training."""

    source: DomainData
    target: DomainData
    window: WindowConfig
    scaler: str = "zscore"
    """The scaler plugin that fitted the robots' scalings."""
    extra_sources: tuple[DomainData, ...] = ()
    """The source robots beyond ``source``, in the config's order (domains 2, 3, ...)."""

    @property
    def sources(self) -> tuple[DomainData, ...]:
        """Every source robot: ``source``, then ``extra_sources``."""
        return (self.source, *self.extra_sources)

    @property
    def domains(self) -> tuple[DomainData, ...]:
        """Every robot, indexed by its domain: source, target, then the further sources."""
        return (self.source, self.target, *self.extra_sources)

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


@dataclass(frozen=True)
class RobotRecordings:
    """A further source robot as :func:`build_dataset` takes it: its display name, its
    recordings and its descriptor (None: the scaler gets none)."""

    name: str
    recordings: list[Recording]
    descriptor: RobotDescriptor | None = None


def _scalings(
    scaler: Scaler | str,
    feats: dict[int, dict[str, list[np.ndarray]]],
    groups: dict[int, dict[str, list[Recording]]],
    names: dict[int, str],
    f_names: list[str],
    descriptors: dict[int, RobotDescriptor | None],
) -> tuple[str, dict[int, Scaling]]:
    """Each domain's scaling: the source's and the target's from one ``fit``, each further
    source's from its own ``fit`` with the target, which must give the target the same."""
    if isinstance(scaler, str):
        from dadyn.registry import registry

        scaler = registry("scalers").create(scaler)
    inputs = {
        d: ScalerInput(
            names[d],
            tuple(f_names),
            {r.recording_id: x for r, x in zip(groups[d]["train"], feats[d]["train"], strict=True)},
            descriptors[d],
        )
        for d in groups
    }
    src, tgt = scaler.fit(inputs[0], inputs[1])
    fitted = {0: src, 1: tgt}
    for d in sorted(groups)[2:]:
        fitted[d], again = scaler.fit(inputs[d], inputs[1])
        if not again.equals(tgt):
            raise DadynError(
                f"scaler {scaler.name!r} scales the target {names[1]!r} by the source's data "
                f"(differently beside {names[0]!r} and {names[d]!r}), so it cannot scale several "
                "sources: give --scaler zscore, or similarity with "
                "scaler.params.standardise=per-robot (each robot scaled by its own data)"
            )
    for d, scaling in fitted.items():
        if scaling.n_features != len(f_names):
            raise DadynError(
                f"scaler {scaler.name!r} gave robot {names[d]!r} a scaling of "
                f"{scaling.n_features} features, expected {len(f_names)}"
            )
    return scaler.name, fitted


def build_dataset(
    source: list[Recording],
    target: list[Recording],
    *,
    window: WindowConfig | None = None,
    scaler: Scaler | str = "zscore",
    source_name: str = "source",
    target_name: str = "target",
    descriptors: tuple[RobotDescriptor, RobotDescriptor] | None = None,
    extra_sources: Sequence[RobotRecordings] = (),
) -> TransferDataset:
    """Split, scale (a ``scaler`` plugin or its name, fitted on the training recordings'
    features only) and window the robots' recordings.

    ``descriptors`` (source, target) are handed to the scaler (``similarity`` needs them);
    ``extra_sources`` are further source robots (domains 2, 3, ...), each with its own.
    """
    window = window or WindowConfig()
    groups = {0: _by_split(source, source_name), 1: _by_split(target, target_name)}
    names = {0: source_name, 1: target_name}
    robot_descriptors: dict[int, RobotDescriptor | None] = {
        d: None if descriptors is None else descriptors[d] for d in (0, 1)
    }
    for d, extra in enumerate(extra_sources, start=2):
        groups[d] = _by_split(extra.recordings, extra.name)
        names[d] = extra.name
        robot_descriptors[d] = extra.descriptor
    fins = {
        d: {count_fins(r.table.columns) for rs in g.values() for r in rs} for d, g in groups.items()
    }
    for d, counts in fins.items():
        if len(counts) != 1:
            raise DadynError(f"robot {names[d]!r}: recordings disagree on fin count {counts}")
    per_fin = {
        d: {"fin_freq" not in r.table.columns for rs in g.values() for r in rs}
        for d, g in groups.items()
    }
    n_fins = {d: counts.pop() for d, counts in fins.items()}
    f_names = {d: feature_names(n_fins[d], per_fin_freq=per_fin[d].pop()) for d in groups}
    for d in sorted(groups)[1:]:
        first = 0 if d == 1 else d
        if f_names[first] != f_names[1]:
            only_first = sorted(set(f_names[first]) - set(f_names[1]))
            only_target = sorted(set(f_names[1]) - set(f_names[first]))
            raise DadynError(
                f"robots {names[first]!r} and {target_name!r} have different feature sets: "
                f"only {names[first]}: {only_first}; only {target_name}: {only_target}. "
                "Map them onto one fin layout first."
            )
    f_src = f_names[0]
    feats = {d: {s: [features(r.table) for r in g[s]] for s in SPLITS} for d, g in groups.items()}
    scaler_name, scalings = _scalings(scaler, feats, groups, names, f_src, robot_descriptors)
    acts = action_slice(n_fins[0])
    domains: dict[int, DomainData] = {}
    for d in groups:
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
    extras = tuple(domains[d] for d in sorted(domains)[2:])
    return TransferDataset(domains[0], domains[1], window, scaler_name, extras)
