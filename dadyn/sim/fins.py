"""Oscillating fins: geometry as arrays, and the closed-form mean-thrust model.

A fin turns about its shaft ``s`` by ``θ(t) = A sin(2π f t) + φc`` (servo-lagged). Its blade runs
from the root along ``e(θ) = −R(s, θ) d₀`` (aft of the shaft at θ = 0, so the thrust at zero
offset points along the reference direction ``d₀``); the chord lies along the shaft, and the
blade normal is ``n(θ) = s × e(θ) = sin θ d₀ − cos θ (s × d₀)``, the direction a point of the
blade moves when θ grows.

Forces (sim-physics.md, all [E]):

- mean thrust along ``d̄ = R(s, φc) d₀`` (Rodrigues; ``d₀ ⊥ s``):
  ``T̄ = C_T ρ S (f A L_f)² (1 − J/J₀)₊``, ``J = u∥ / (2π f A L_f)``, with ``A`` the servo's
  output amplitude; the instantaneous thrust is ``T̄ θ̇² / ⟨θ̇²⟩``, which averages to ``T̄`` and
  carries the 2f ripple;
- blade-element normal force ``−½ ρ C_N c ∫ w|w| dr · n`` with ``w = r θ̇ + v_n`` the blade's
  normal speed through the water (``v_n`` the body's velocity at the element along ``n``, less
  its part along ``d̄``, which the advance ratio already accounts for), plus the reaction of the
  blade's own added mass, the rate of change of its fluid impulse ``(ρ π c²/4) r θ̇ n``:
  ``−(ρ π c²/4) ∫ r (θ̈ n − θ̇² e) dr`` (the centripetal part keeps its cycle mean at zero, as
  in an ideal fluid); both times the flexibility factor;
- servo: ``θ̇ = (θ_cmd − θ) / τ``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dadyn.robot import RobotDescriptor


@dataclass(frozen=True)
class FinGeometry:
    """The fins of a robot as arrays, in the descriptor's fin order.

    Attributes
    ----------
    root, shaft, ref, b0
        (n, 3) root position, shaft axis, reference thrust direction ``d₀`` and ``s × d₀``.
    area, length, chord
        (n,) blade area S, span L_f and chord c.
    lateral
        (n,) True for lateral fins (the depth hold acts on them).
    offset_lo, offset_hi, amp_max
        (n,) command limits.
    nodes, weights
        (n, k) Gauss–Legendre points along the span ``[0, L_f]`` and their weights.
    """

    root: np.ndarray
    shaft: np.ndarray
    ref: np.ndarray
    b0: np.ndarray
    area: np.ndarray
    length: np.ndarray
    chord: np.ndarray
    lateral: np.ndarray
    offset_lo: np.ndarray
    offset_hi: np.ndarray
    amp_max: np.ndarray
    nodes: np.ndarray
    weights: np.ndarray

    @property
    def n(self) -> int:
        return int(self.root.shape[0])


def fin_geometry(descriptor: RobotDescriptor, blade_elements: int = 4) -> FinGeometry:
    """The descriptor's fins as arrays, with a ``blade_elements``-point Gauss rule per span."""
    x, w = np.polynomial.legendre.leggauss(blade_elements)
    fins = descriptor.fins
    length = np.array([f.length for f in fins])
    shaft = np.array([f.shaft_axis for f in fins], dtype=float)
    ref = np.array([f.reference_direction for f in fins], dtype=float)
    return FinGeometry(
        root=np.array([f.position for f in fins], dtype=float),
        shaft=shaft,
        ref=ref,
        b0=np.cross(shaft, ref),
        area=np.array([f.area for f in fins]),
        length=length,
        chord=np.array([f.chord for f in fins], dtype=float),
        lateral=np.array([f.role == "lateral" for f in fins]),
        offset_lo=np.array([f.offset_range[0] for f in fins]),
        offset_hi=np.array([f.offset_range[1] for f in fins]),
        amp_max=np.array([f.amplitude_range[1] for f in fins]),
        nodes=0.5 * length[:, None] * (x[None, :] + 1.0),
        weights=0.5 * length[:, None] * w[None, :],
    )


def thrust_direction(fins: FinGeometry, offset: np.ndarray) -> np.ndarray:
    """Mean-thrust directions ``d̄ = cos φc d₀ + sin φc (s × d₀)``, shape (..., n, 3)."""
    phi = np.asarray(offset, dtype=float)[..., None]
    return np.cos(phi) * fins.ref + np.sin(phi) * fins.b0


def servo_amplitude(amp: np.ndarray | float, freq: np.ndarray | float, lag: float) -> np.ndarray:
    """Steady-state amplitude of ``A sin(2π f t)`` through the first-order servo lag."""
    return np.asarray(amp) / np.sqrt(1.0 + (2.0 * math.pi * np.asarray(freq) * lag) ** 2)


def mean_thrust(
    fins: FinGeometry,
    *,
    rho: float,
    thrust_coefficient: float,
    advance_ratio_zero: float,
    amp: np.ndarray | float,
    freq: np.ndarray | float,
    u_parallel: np.ndarray | float,
) -> np.ndarray:
    """Closed-form cycle-mean thrust per fin ``C_T ρ S (f A L)² (1 − J/J₀)₊`` [N].

    ``amp`` is the amplitude the blade really makes (see :func:`servo_amplitude`); ``u_parallel``
    the water speed of the fin root along its thrust direction.
    """
    tip = np.asarray(freq) * np.asarray(amp) * fins.length
    with np.errstate(divide="ignore", invalid="ignore"):
        j = np.asarray(u_parallel) / (2.0 * math.pi * tip)
        factor = np.where(tip > 0, np.clip(1.0 - j / advance_ratio_zero, 0.0, None), 0.0)
    return thrust_coefficient * rho * fins.area * tip**2 * factor
