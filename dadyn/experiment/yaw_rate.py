"""Where a row's yaw rate comes from: its model, the gyro plus a learned residual, or the gyro.

The camera-derived wz label is a smoothed yaw rate; the robot's own ``gyro_z`` follows the
true rate closely. ``head.wz_from``:

- ``model`` (the paper's): every component from the row's model;
- ``gyro-residual``: the rows learn ``wz − gyro_z`` (the label less the gyro at the same
  sample, in SI before the label scale), and their wz is the window's last ``gyro_z`` plus
  that residual: the label's yaw rate where trained on labels, at the gyro's bandwidth;
- ``gyro``: the rows' wz is the window's last ``gyro_z``, unchanged (vx, vy from the model),
  for a consumer that wants the instantaneous rate.

Rows that learn nothing (``RowSpec.learns`` false, e.g. ``gyro``) are left as they are.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Literal

import numpy as np
import torch

from dadyn.data.dataset import DomainData
from dadyn.data.windows import WindowSet
from dadyn.errors import DadynError

WzFrom = Literal["model", "gyro-residual", "gyro"]
GYRO_FEATURE = "gyro_z"
WZ = 2
"""The column of wz among (vx, vy, wz)."""


def _gyro_column(domain: DomainData) -> int:
    if GYRO_FEATURE not in domain.feature_names:
        raise DadynError(
            f"head.wz_from needs a {GYRO_FEATURE!r} feature; robot {domain.robot!r} has "
            f"{domain.feature_names}"
        )
    return domain.feature_names.index(GYRO_FEATURE)


def sample_gyro(domain: DomainData, ws: WindowSet) -> torch.Tensor:
    """``gyro_z`` [rad/s] of every sample of ``ws`` (N,): the scaled samples mapped back
    through ``domain``'s scaling."""
    j = _gyro_column(domain)
    scaling = domain.scaling
    return ws.samples[:, j].double() * float(scaling.scale[j]) + float(scaling.offset[j])


def residual_windows(domain: DomainData, ws: WindowSet) -> WindowSet:
    """``ws`` whose wz targets are the label less the gyro at the same sample (SI)."""
    targets = ws.targets.clone()
    targets[:, WZ] = (targets[:, WZ].double() - sample_gyro(domain, ws)).to(targets.dtype)
    return dataclasses.replace(ws, targets=targets)


def last_gyro(domain: DomainData, ws: WindowSet) -> np.ndarray:
    """The gyro at each window's last sample [rad/s] (W,)."""
    ends = ws.starts + ws.config.length - 1
    return sample_gyro(domain, ws)[ends].numpy()


def anchored(
    predict: Callable[[WindowSet], np.ndarray],
    wz_from: WzFrom,
    domain_of: Callable[[WindowSet], DomainData],
    divisor_of: Callable[[WindowSet], float],
) -> Callable[[WindowSet], np.ndarray]:
    """``predict`` (windows → heads' units) with its wz taken as ``wz_from`` says;
    ``divisor_of`` gives the wz label divisor of the windows' robot."""
    if wz_from == "model":
        return predict

    def wrapped(ws: WindowSet) -> np.ndarray:
        out = np.array(predict(ws), dtype=np.float32, copy=True)
        gyro = last_gyro(domain_of(ws), ws) / divisor_of(ws)
        out[:, WZ] = (out[:, WZ] + gyro) if wz_from == "gyro-residual" else gyro
        return out

    return wrapped
