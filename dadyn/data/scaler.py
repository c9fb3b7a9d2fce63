"""The Scaler interface: what the models see of each robot's features and labels.

A scaler is fitted once per run, before any model, on both robots' *training* features and
descriptors, and gives each robot a :class:`Scaling`: an affine map of every feature column
(``(x − offset) / scale``) and a divisor of the labels (vx, vy, wz). The heads learn labels
divided by their robot's divisor; the run multiplies the target's predictions back by the
*target's* divisor, so predictions are in SI units. Labels never reach a scaler
(:class:`ScalerInput` has none), so no scaler can peek at the target's ground truth.

Built-in scalers (``dadyn.scalers`` entry points) are described in ``docs/similarity.md``.
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from sklearn.preprocessing import StandardScaler

from dadyn.data.features import feature_names, features
from dadyn.data.recording import Recording
from dadyn.data.schema import FIN_FREQ_COLUMN, count_fins
from dadyn.errors import DadynError
from dadyn.plugin import Plugin
from dadyn.robot import RobotDescriptor

LABEL_NAMES: tuple[str, ...] = ("vx", "vy", "wz")


@dataclass(frozen=True)
class ScalerInput:
    """One robot's training data as a scaler sees it: features and descriptor, no labels.

    Attributes
    ----------
    robot
        The robot's name, for error messages.
    feature_names
        The feature columns (:func:`dadyn.data.features.feature_names`), in order.
    recordings
        Recording id → its (N × F) float64 feature matrix, for every *training* recording.
    descriptor
        The robot's body, fins and sensors (``None`` when the caller has none: a scaler that
        needs one refuses it).
    """

    robot: str
    feature_names: tuple[str, ...]
    recordings: Mapping[str, np.ndarray]
    descriptor: RobotDescriptor | None = None

    def __post_init__(self) -> None:
        if not self.recordings:
            raise DadynError(f"robot {self.robot!r}: no training recordings to fit a scaler on")
        width = len(self.feature_names)
        for rid, x in self.recordings.items():
            if x.ndim != 2 or x.shape[1] != width:
                raise DadynError(
                    f"robot {self.robot!r}: recording {rid!r} has features of shape {x.shape}, "
                    f"expected (N, {width}) for {width} feature names"
                )

    @property
    def features(self) -> np.ndarray:
        """All training samples, stacked in recording order (N × F)."""
        return np.concatenate(list(self.recordings.values()))

    def column(self, name: str) -> np.ndarray:
        """One feature column over all training samples."""
        return self.features[:, self.index(name)]

    def index(self, name: str) -> int:
        """Where feature ``name`` sits among the columns."""
        try:
            return self.feature_names.index(name)
        except ValueError:
            raise DadynError(
                f"robot {self.robot!r} has no feature {name!r}; its features: "
                f"{', '.join(self.feature_names)}"
            ) from None

    def fin_commands(self, recording: str) -> tuple[np.ndarray, np.ndarray]:
        """Amplitudes [rad] and frequencies [Hz] of every fin at every sample of one
        recording, each (N × fins); a shared ``fin_freq`` is repeated for each fin."""
        x = self.recordings[recording]
        n = count_fins(self.feature_names)
        amp = np.stack([x[:, self.index(f"fin{i}_amp")] for i in range(1, n + 1)], axis=1)
        if FIN_FREQ_COLUMN in self.feature_names:
            freq = np.repeat(x[:, self.index(FIN_FREQ_COLUMN)][:, None], n, axis=1)
        else:
            freq = np.stack([x[:, self.index(f"fin{i}_freq")] for i in range(1, n + 1)], axis=1)
        return amp, freq


def scaler_input(
    robot: str, recordings: Sequence[Recording], descriptor: RobotDescriptor | None = None
) -> ScalerInput:
    """The scaler's view of ``recordings`` (one fin layout): their features, no labels."""
    columns = recordings[0].table.columns
    names = feature_names(count_fins(columns), per_fin_freq=FIN_FREQ_COLUMN not in columns)
    feats = {r.recording_id: features(r.table) for r in recordings}
    return ScalerInput(robot, tuple(names), feats, descriptor)


def _vector(values: Any, n: int, what: str, dtype: type) -> np.ndarray:
    out = np.asarray(values, dtype=dtype)
    if out.shape != (n,):
        raise DadynError(f"a scaling's {what} has shape {out.shape}, expected ({n},)")
    if not np.isfinite(out).all():
        raise DadynError(f"a scaling's {what} is not finite: {out.tolist()}")
    return out


@dataclass(frozen=True)
class Scaling:
    """One robot's fitted scaling: features ``(x − offset) / scale``, labels ``y / label_scale``.

    Every scale is finite and positive (checked on construction), so no batch ever holds an
    inf or a NaN made by a division by zero.

    Attributes
    ----------
    offset, scale
        Per feature column (F,), float64.
    label_scale
        The (3,) float32 divisor of vx, vy, wz (ones: the heads learn SI labels).
    stats
        Named figures of the fit (e.g. the fin-tip speed ``u_ref``), saved with the run.
    """

    offset: np.ndarray
    scale: np.ndarray
    label_scale: np.ndarray = field(default_factory=lambda: np.ones(3, np.float32))
    stats: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if np.ndim(self.offset) != 1:
            raise DadynError(
                f"a scaling's offset must be one number per feature, got shape "
                f"{np.shape(self.offset)}"
            )
        n = len(self.offset)
        object.__setattr__(self, "offset", _vector(self.offset, n, "offset", np.float64))
        object.__setattr__(self, "scale", _vector(self.scale, n, "scale", np.float64))
        label = _vector(self.label_scale, 3, "label scale", np.float32)
        object.__setattr__(self, "label_scale", label)
        for what, v in (("scale", self.scale), ("label scale", label)):
            if not (v > 0).all():
                raise DadynError(f"a scaling's {what} must be positive, got {v.tolist()}")

    @property
    def n_features(self) -> int:
        return len(self.offset)

    def features(self, x: np.ndarray) -> np.ndarray:
        """Scaled features (float64) of raw ones (N × F)."""
        return (np.asarray(x, dtype=np.float64) - self.offset) / self.scale

    def inverse_features(self, z: np.ndarray) -> np.ndarray:
        """Raw features of scaled ones."""
        return np.asarray(z, dtype=np.float64) * self.scale + self.offset

    def labels(self, y: np.ndarray) -> np.ndarray:
        """Labels in the heads' units (float32) of SI ones (N × 3)."""
        return (np.asarray(y, dtype=np.float32) / self.label_scale).astype(np.float32)

    def inverse_labels(self, y: np.ndarray) -> np.ndarray:
        """SI labels of predictions in the heads' units."""
        return np.asarray(y, dtype=np.float32) * self.label_scale

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready form; :meth:`from_dict` reads it back exactly."""
        return {
            "offset": self.offset.tolist(),
            "scale": self.scale.tolist(),
            "label_scale": self.label_scale.tolist(),
            "stats": {k: float(v) for k, v in self.stats.items()},
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Scaling:
        """The scaling :meth:`to_dict` wrote."""
        try:
            return cls(
                offset=np.asarray(data["offset"], np.float64),
                scale=np.asarray(data["scale"], np.float64),
                label_scale=np.asarray(data["label_scale"], np.float32),
                stats=dict(data.get("stats", {})),
            )
        except (KeyError, TypeError) as exc:
            raise DadynError(f"not a saved scaling: {exc!r}") from exc

    def equals(self, other: Scaling) -> bool:
        """Whether two scalings map every feature and label alike (bit for bit)."""
        return (
            np.array_equal(self.offset, other.offset)
            and np.array_equal(self.scale, other.scale)
            and np.array_equal(self.label_scale, other.label_scale)
        )


class Scaler(Plugin):
    """Fits each robot's :class:`Scaling` from both robots' training features and descriptors.

    What the experiment and the conformance check (:func:`dadyn.testing.check_scaler`) rely
    on, all declared here:

    - the constructor is ``(config=None)``, built by ``from_config(config)``;
    - :meth:`fit` returns the (source, target) scalings, the same for the same input, and
      leaves its inputs unchanged;
    - what it cannot scale (a missing descriptor field, a constant column, fins that never
      move) is refused with a :class:`~dadyn.errors.DadynError` naming the robot, the field
      and the scaler, before any model trains.
    """

    @abstractmethod
    def fit(self, source: ScalerInput, target: ScalerInput) -> tuple[Scaling, Scaling]:
        """The source's and the target's scalings."""


def standardisation(
    x: np.ndarray, names: Sequence[str], *, robot: str, scaler: str
) -> tuple[np.ndarray, np.ndarray]:
    """Column means and standard deviations of ``x`` (N × F), by scikit-learn's
    :class:`~sklearn.preprocessing.StandardScaler`.

    Raises
    ------
    DadynError
        A column that is constant over the samples: standardising it would divide by zero.
    """
    fitted = StandardScaler().fit(x)
    mean, std = fitted.mean_, np.sqrt(fitted.var_)
    flat = std <= 10 * np.finfo(np.float64).eps * np.maximum(1.0, np.abs(mean))
    if flat.any():
        cols = ", ".join(f"{names[j]!r} (= {mean[j]:.6g})" for j in np.flatnonzero(flat))
        raise DadynError(
            f"robot {robot!r}: feature {cols} is constant over the training recordings, so "
            f"scaler {scaler!r} cannot standardise it (it would divide by zero); record it "
            "varying (e.g. several fin frequencies), or map the robot's columns so it is not a "
            "feature"
        )
    return fitted.mean_, fitted.scale_


def zscore(inp: ScalerInput, *, scaler: str) -> Scaling:
    """The standardisation of ``inp``'s training features, with SI labels."""
    mean, std = standardisation(inp.features, inp.feature_names, robot=inp.robot, scaler=scaler)
    return Scaling(offset=mean, scale=std)
