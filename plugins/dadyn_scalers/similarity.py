"""The ``similarity`` scaler: dimensionless features and labels from each robot's body and fins.

Each feature group is divided by the reference scale that makes it dimensionless for a
fin-driven body (``docs/similarity.md`` gives the argument for each):

- speeds (the labels vx, vy) by the fin-tip speed ``u_ref = 2π f Ā L_f`` (advance ratio);
- rates (gyro, the label wz) by ``2π f̄`` (``rate="frequency"``, the Strouhal argument) or by
  ``u_ref / L`` (``rate="speed-over-length"``, yaw rate as speed over body length);
- accelerations by ``u_ref · ω_ref`` (``acceleration="fin"``) or by ``g`` (``"gravity"``, Froude);
- depth (pressure about its mean) by ``ρ g L``; frequencies by the mean frequency ``f̄``;
  angles, amplitudes and offsets' sin/cos are dimensionless already.

f̄ and Ā are means over the robot's *training commands*, L the hull length and L_f the mean fin
length of its descriptor: no label enters. The dimensionless features are then standardised
once, with the source's statistics (``standardise="source"``, the default: one map for both
robots, so similar robots' features stay alike), with both robots' (``"pooled"``), or per
robot (``"per-robot"``: the features of ``zscore``, the labels dimensionless).
"""

from __future__ import annotations

import re
from typing import Literal

import numpy as np
from pydantic import Field

from dadyn.data.label_scale import fin_tip_speeds
from dadyn.data.scaler import Scaler, ScalerInput, Scaling, standardisation
from dadyn.errors import DadynError
from dadyn.plugin import PluginConfig
from dadyn.robot import RobotDescriptor

G0 = 9.80665
"""Standard gravity [m/s²]."""

Group = Literal["depth", "angle", "rate", "acceleration", "frequency"]

_GROUPS: tuple[tuple[str, Group], ...] = (
    (r"pressure", "depth"),
    (r"roll|pitch", "angle"),
    (r"gyro_[xyz]", "rate"),
    (r"acc_[xyz]", "acceleration"),
    (r"fin\d+_amp|sin\(fin\d+_offset\)|cos\(fin\d+_offset\)", "angle"),
    (r"fin_freq|fin\d+_freq", "frequency"),
)


def feature_group(name: str) -> Group:
    """The physical group of a feature column, which fixes its reference scale."""
    for pattern, group in _GROUPS:
        if re.fullmatch(pattern, name):
            return group
    raise DadynError(
        f"scaler 'similarity' has no physical scale for feature {name!r}; it knows pressure, "
        "roll, pitch, gyro_*, acc_*, fin amplitudes, offsets and frequencies"
    )


class SimilarityConfig(PluginConfig):
    """How the ``similarity`` scaler makes each group dimensionless."""

    rate: Literal["frequency", "speed-over-length"] = Field(
        default="frequency",
        description="reference rate of gyro and wz: 2π f̄ ('frequency') or u_ref / L",
    )
    acceleration: Literal["fin", "gravity"] = Field(
        default="fin", description="reference acceleration: u_ref · ω_ref ('fin') or g"
    )
    standardise: Literal["source", "pooled", "per-robot"] = Field(
        default="source",
        description="whose statistics standardise the dimensionless features",
    )
    water_density: float = Field(
        default=1000.0, gt=0, description="water density ρ in kg/m³, of the depth scale ρ g L"
    )


def _descriptor(inp: ScalerInput) -> RobotDescriptor:
    if inp.descriptor is None:
        raise DadynError(
            f"robot {inp.robot!r} has no descriptor, and scaler 'similarity' needs its hull "
            "length and fin lengths: give the robot a descriptor (robot.toml), or use --scaler "
            "zscore"
        )
    return inp.descriptor


def reference_scales(inp: ScalerInput, config: SimilarityConfig) -> dict[str, float]:
    """The robot's reference scales: ``u_ref`` [m/s], ``w_ref`` [rad/s], ``a_ref`` [m/s²],
    ``f_ref`` [Hz] and ``depth_scale`` ρ g L [Pa], from its descriptor and training commands."""
    desc = _descriptor(inp)
    commands = {rid: inp.fin_commands(rid) for rid in inp.recordings}
    u_ref, omega = fin_tip_speeds(inp.robot, desc.mean_fin_length, commands)
    w_ref = omega if config.rate == "frequency" else u_ref / desc.length
    a_ref = u_ref * w_ref if config.acceleration == "fin" else G0
    return {
        "u_ref": u_ref,
        "w_ref": w_ref,
        "a_ref": a_ref,
        "f_ref": omega / (2 * np.pi),
        "depth_scale": config.water_density * G0 * desc.length,
    }


def dimensionless(inp: ScalerInput, refs: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """Per-column offset and scale that make ``inp``'s features dimensionless: pressure about
    its training mean over ρ g L, each other group over its reference (angles over 1)."""
    per_group = {
        "depth": refs["depth_scale"],
        "angle": 1.0,
        "rate": refs["w_ref"],
        "acceleration": refs["a_ref"],
        "frequency": refs["f_ref"],
    }
    groups = [feature_group(n) for n in inp.feature_names]
    scale = np.array([per_group[g] for g in groups], dtype=np.float64)
    offset = np.zeros(len(groups))
    depth = [j for j, g in enumerate(groups) if g == "depth"]
    offset[depth] = inp.features[:, depth].mean(axis=0)
    return offset, scale


class SimilarityScaler(Scaler):
    """Dimensionless features and labels by each robot's own fin kinematics and body length."""

    name = "similarity"
    Config = SimilarityConfig
    config: SimilarityConfig

    def __init__(self, config: SimilarityConfig | None = None) -> None:
        self.config = config or SimilarityConfig()

    def _labels(self, refs: dict[str, float]) -> np.ndarray:
        return np.array([refs["u_ref"], refs["u_ref"], refs["w_ref"]], dtype=np.float32)

    def fit(self, source: ScalerInput, target: ScalerInput) -> tuple[Scaling, Scaling]:
        for name in source.feature_names:
            feature_group(name)
        refs = [reference_scales(inp, self.config) for inp in (source, target)]
        if self.config.standardise == "per-robot":
            return tuple(  # type: ignore[return-value]
                Scaling(*self._std(inp.features, inp), self._labels(r), r)
                for inp, r in zip((source, target), refs, strict=True)
            )
        phys = [dimensionless(inp, r) for inp, r in zip((source, target), refs, strict=True)]
        dimless = [
            (inp.features - c) / s for inp, (c, s) in zip((source, target), phys, strict=True)
        ]
        pool = dimless[0] if self.config.standardise == "source" else np.concatenate(dimless)
        mean, std = self._std(pool, source)
        return tuple(  # type: ignore[return-value]
            Scaling(offset=c + mean * s, scale=std * s, label_scale=self._labels(r), stats=r)
            for (c, s), r in zip(phys, refs, strict=True)
        )

    def _std(self, x: np.ndarray, inp: ScalerInput) -> tuple[np.ndarray, np.ndarray]:
        return standardisation(x, inp.feature_names, robot=inp.robot, scaler=self.name)
