"""The transfer dataset: both robots' recordings split, scaled and cut into windows.

Splits follow the recordings' split hints, never single windows (windows of one run overlap).
Scaling is fitted on training recordings only, **per robot** by default: each robot's features
are standardised by its own training statistics, so that a 2 cm/s and a 20 cm/s robot, or a
1 m and a 3 m depth, meet the encoder on one scale and the latent alignment is left with the
dynamics, not with units. ``scaling="pooled"`` fits one scaler on both robots' training data.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from sklearn.preprocessing import StandardScaler

from dadyn.data.features import action_slice, feature_names, features, labels
from dadyn.data.label_scale import fin_tip_scale
from dadyn.data.recording import Recording, Split
from dadyn.data.schema import count_fins
from dadyn.data.windows import WindowConfig, WindowSet, make_window_set

SPLITS: tuple[Split, ...] = ("train", "val", "test")


@dataclass
class DomainData:
    """One robot's windows per split and the scaler fitted on its training recordings."""

    robot: str
    domain: int
    splits: dict[str, WindowSet]
    scaler: StandardScaler
    feature_names: list[str]
    fin_tip_scale: np.ndarray | None = None
    """(u_ref, u_ref, w_ref) from the training commands (:mod:`dadyn.data.label_scale`), when
    the robot's fin length was given."""


@dataclass
class TransferDataset:
    """Source (domain 0) and target (domain 1) data, ready for training."""

    source: DomainData
    target: DomainData
    window: WindowConfig

    @property
    def n_features(self) -> int:
        return len(self.source.feature_names)

    @property
    def action_dim(self) -> int:
        return self.source.splits["train"].action_dim


def _by_split(recordings: list[Recording], robot: str) -> dict[str, list[Recording]]:
    out: dict[str, list[Recording]] = {s: [] for s in SPLITS}
    for rec in recordings:
        if rec.meta.split is None:
            raise ValueError(
                f"robot {robot!r}: recording {rec.recording_id!r} has no split hint "
                "(train/val/test) in its sidecar"
            )
        out[rec.meta.split].append(rec)
    missing = [s for s in SPLITS if not out[s]]
    if missing:
        raise ValueError(f"robot {robot!r} has no {'/'.join(missing)} recording(s)")
    return out


def build_dataset(
    source: list[Recording],
    target: list[Recording],
    *,
    window: WindowConfig | None = None,
    scaling: Literal["per-robot", "pooled"] = "per-robot",
    source_name: str = "source",
    target_name: str = "target",
    fin_lengths: tuple[float, float] | None = None,
) -> TransferDataset:
    """Split, scale (fitted on training recordings only) and window both robots' recordings.

    With ``fin_lengths`` (source, target), each robot also gets its fin-tip label scale from
    its training recordings' commands.
    """
    window = window or WindowConfig()
    groups = {0: _by_split(source, source_name), 1: _by_split(target, target_name)}
    names = {0: source_name, 1: target_name}
    fins = {
        d: {count_fins(r.table.columns) for rs in g.values() for r in rs} for d, g in groups.items()
    }
    for d, counts in fins.items():
        if len(counts) != 1:
            raise ValueError(f"robot {names[d]!r}: recordings disagree on fin count {counts}")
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
        raise ValueError(
            f"robots {source_name!r} and {target_name!r} have different feature sets: "
            f"only {source_name}: {only_src}; only {target_name}: {only_tgt}. "
            "Map them onto one fin layout first."
        )
    feats = {d: {s: [features(r.table) for r in g[s]] for s in SPLITS} for d, g in groups.items()}
    scalers: dict[int, StandardScaler] = {}
    if scaling == "pooled":
        pooled = StandardScaler().fit(np.concatenate(feats[0]["train"] + feats[1]["train"]))
        scalers = {0: pooled, 1: pooled}
    elif scaling == "per-robot":
        scalers = {d: StandardScaler().fit(np.concatenate(feats[d]["train"])) for d in (0, 1)}
    else:
        raise ValueError(f"scaling must be 'per-robot' or 'pooled', got {scaling!r}")
    acts = action_slice(n_src)
    domains: dict[int, DomainData] = {}
    for d in (0, 1):
        splits = {
            s: make_window_set(
                [scalers[d].transform(f).astype(np.float32) for f in feats[d][s]],
                [labels(r.table) for r in groups[d][s]],
                [r.recording_id for r in groups[d][s]],
                action_columns=acts,
                domain=d,
                config=window,
                times=[r.table["time"].to_numpy(np.float64) for r in groups[d][s]],
            )
            for s in SPLITS
        }
        tip = (
            fin_tip_scale(names[d], fin_lengths[d], groups[d]["train"])
            if fin_lengths is not None
            else None
        )
        domains[d] = DomainData(names[d], d, splits, scalers[d], f_src, tip)
    return TransferDataset(domains[0], domains[1], window)
