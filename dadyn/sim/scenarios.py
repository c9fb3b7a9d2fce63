"""Seeded command programs: forward gaits, turns, reversals, hovering, manoeuvres and mixtures.

A :class:`Program` is a sequence of :class:`Segment` s, each holding per-fin amplitude and offset
targets and one shared frequency for a few seconds; a segment ramps from the previous targets
with a smoothstep over its ``ramp`` seconds. Every generator draws from ranges taken from the
descriptor (amplitude ``[0, A_max]``, lateral offsets ``[−π, π]``, vertical offsets within their
limit, frequency range), so one seed gives analogous programs on robots of different size.

Programs give the *open-loop* offsets; the simulator's depth hold adds a small correction to
the lateral fins (:mod:`dadyn.sim.integrate`), and the recording holds what the fins received.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from dadyn.robot import RobotDescriptor

GAITS: dict[str, tuple[tuple[float, float], tuple[float, float]]] = {
    "slow": ((0.0, 1.0 / 3.0), (0.3, 0.6)),
    "cruise": ((1.0 / 3.0, 2.0 / 3.0), (0.5, 0.85)),
    "fast": ((2.0 / 3.0, 1.0), (0.8, 1.0)),
}
"""Gait → (frequency band as fractions of the range, amplitude band as fractions of A_max)."""

BACK_MARGIN = (0.05, 0.35)
"""Backward offsets are ±(π − m), m in this range [rad], leaving room for the depth hold."""


@dataclass(frozen=True)
class Segment:
    """Constant command targets held for ``duration`` seconds, reached over ``ramp`` seconds."""

    kind: str
    duration: float
    amp: tuple[float, ...]
    offset: tuple[float, ...]
    freq: float
    ramp: float = 1.0


@dataclass(frozen=True)
class Commands:
    """Commands on the control grid: ``time`` (K,), ``amp`` and ``offset`` (K, n), ``freq`` (K,)."""

    time: np.ndarray
    amp: np.ndarray
    offset: np.ndarray
    freq: np.ndarray

    @property
    def phase(self) -> np.ndarray:
        """Oscillation phase ψ = 2π ∫ f dt (trapezoidal, exact for f linear between ticks)."""
        dt = np.diff(self.time)
        steps = 2.0 * math.pi * dt * 0.5 * (self.freq[1:] + self.freq[:-1])
        return np.concatenate([[0.0], np.cumsum(steps)])


@dataclass(frozen=True)
class Program:
    """A named, seeded command program for one robot."""

    name: str
    seed: int | None
    segments: tuple[Segment, ...]

    @property
    def duration(self) -> float:
        return float(sum(s.duration for s in self.segments))

    def commands(self, rate: float, n_fins: int) -> Commands:
        """Sample the program at ``rate`` [Hz]; the fins start from rest (zero amplitude)."""
        n = round(self.duration * rate) + 1
        t = np.arange(n) / rate
        first = self.segments[0]
        amp = np.zeros((n, n_fins))
        off = np.empty((n, n_fins))
        freq = np.empty(n)
        prev_a = np.zeros(n_fins)
        prev_o = np.asarray(first.offset, float)
        prev_f = first.freq
        start = 0.0
        for seg in self.segments:
            end = start + seg.duration
            rows = (
                (t >= start - 1e-9) & (t < end - 1e-9)
                if seg is not self.segments[-1]
                else t >= start - 1e-9
            )
            tau = t[rows] - start
            ramp = max(seg.ramp, 1e-9)
            x = np.clip(tau / ramp, 0.0, 1.0)
            w = (x * x * (3.0 - 2.0 * x))[:, None]
            target_a = np.asarray(seg.amp, float)
            target_o = np.asarray(seg.offset, float)
            amp[rows] = prev_a + w * (target_a - prev_a)
            off[rows] = prev_o + w * (target_o - prev_o)
            freq[rows] = prev_f + w[:, 0] * (seg.freq - prev_f)
            prev_a, prev_o, prev_f = target_a, target_o, seg.freq
            start = end
        return Commands(time=t, amp=amp, offset=off, freq=freq)


@dataclass(frozen=True)
class _Robot:
    """The command ranges a program generator needs."""

    amp_max: np.ndarray
    lateral: np.ndarray
    left: int
    right: int
    vert_max: float
    f_lo: float
    f_hi: float

    @classmethod
    def of(cls, descriptor: RobotDescriptor) -> _Robot:
        fins = descriptor.fins
        lateral = np.array([f.role == "lateral" for f in fins])
        lat = [i for i, f in enumerate(fins) if f.role == "lateral"]
        if len(lat) != 2:
            raise ValueError(f"programs need two lateral fins, {descriptor.name!r} has {len(lat)}")
        left, right = sorted(lat, key=lambda i: -fins[i].position[1])
        vert = [f.offset_range for f in fins if f.role == "vertical"]
        vert_max = min(min(-lo, hi) for lo, hi in vert) if vert else 0.0
        f_lo = max(f.frequency_range[0] for f in fins)
        f_hi = min(f.frequency_range[1] for f in fins)
        return cls(
            amp_max=np.array([f.amplitude_range[1] for f in fins]),
            lateral=lateral,
            left=left,
            right=right,
            vert_max=vert_max,
            f_lo=f_lo,
            f_hi=f_hi,
        )

    def freq(self, rng: np.random.Generator, band: tuple[float, float] = (0.0, 1.0)) -> float:
        return self.f_lo + (self.f_hi - self.f_lo) * rng.uniform(*band)

    def segment(
        self,
        rng: np.random.Generator,
        kind: str,
        duration: tuple[float, float],
        lat_amp: tuple[float, float],
        vert_amp: float,
        lat_off: tuple[float, float],
        vert_off: float,
        freq: float,
    ) -> Segment:
        """A segment from per-side lateral figures (left, right) and shared vertical ones."""
        amp = np.where(self.lateral, 0.0, vert_amp)
        off = np.where(self.lateral, 0.0, vert_off)
        amp[self.left], amp[self.right] = lat_amp
        off[self.left], off[self.right] = lat_off
        amp = np.clip(amp, 0.0, 1.0) * self.amp_max
        return Segment(
            kind=kind,
            duration=float(rng.uniform(*duration)),
            amp=tuple(float(a) for a in amp),
            offset=tuple(float(o) for o in off),
            freq=float(freq),
            ramp=float(rng.uniform(0.5, 1.5)),
        )


def _backward(rng: np.random.Generator) -> float:
    return float(rng.choice([-1.0, 1.0]) * (math.pi - rng.uniform(*BACK_MARGIN)))


def forward(robot: _Robot, rng: np.random.Generator, gait: str) -> list[Segment]:
    """Straight swimming at a gait: all fins forward, mirrored lateral commands."""
    f_band, a_band = GAITS[gait]
    a = rng.uniform(*a_band)
    av = a * rng.uniform(0.8, 1.0)
    trim = rng.uniform(-0.1, 0.1)
    vtrim = rng.uniform(-0.2, 0.2) * robot.vert_max
    return [
        robot.segment(
            rng,
            f"forward-{gait}",
            (4.0, 10.0),
            (a, a),
            av,
            (trim, trim),
            vtrim,
            robot.freq(rng, f_band),
        )
    ]


def turn(robot: _Robot, rng: np.random.Generator, direction: int) -> list[Segment]:
    """A turn to the left (``direction`` +1, positive yaw rate) or the right (−1).

    The outer lateral fin pushes forward; the inner one pushes less (differential) or backward
    (pivot); the vertical fins' offsets swing their thrust to help.
    """
    outer_amp = rng.uniform(0.5, 1.0)
    if rng.uniform() < 0.5:
        inner_amp, inner_off = rng.uniform(0.0, 0.4), rng.uniform(-0.1, 0.1)
        kind = "turn-differential"
    else:
        inner_amp, inner_off = rng.uniform(0.4, 1.0), _backward(rng)
        kind = "turn-pivot"
    if direction > 0:
        lat_amp, lat_off = (inner_amp, outer_amp), (inner_off, 0.0)
    else:
        lat_amp, lat_off = (outer_amp, inner_amp), (0.0, inner_off)
    vert_off = -direction * rng.uniform(0.4, 1.0) * robot.vert_max
    return [
        robot.segment(
            rng,
            f"{kind}-{'left' if direction > 0 else 'right'}",
            (3.0, 8.0),
            lat_amp,
            rng.uniform(0.2, 0.8),
            lat_off,
            vert_off,
            robot.freq(rng),
        )
    ]


def reversal(robot: _Robot, rng: np.random.Generator) -> list[Segment]:
    """Forward, then backward (lateral fins at ±(π − m), vertical fins nearly idle)."""
    ahead = forward(robot, rng, str(rng.choice(["slow", "cruise"])))
    a = rng.uniform(0.6, 1.0)
    back = _backward(rng)
    astern = robot.segment(
        rng,
        "backward",
        (3.0, 7.0),
        (a, a),
        rng.uniform(0.0, 0.25),
        (back, back),
        0.0,
        robot.freq(rng),
    )
    return [*ahead, astern]


def hover(robot: _Robot, rng: np.random.Generator) -> list[Segment]:
    """Station keeping: lateral fins backward balancing the vertical fins, or (nearly) idle fins."""
    if rng.uniform() < 0.6:
        a = rng.uniform(0.2, 0.7)
        back = _backward(rng)
        return [
            robot.segment(rng, "hover", (3.0, 8.0), (a, a), a, (back, back), 0.0, robot.freq(rng))
        ]
    a = rng.uniform(0.0, 0.1)
    return [robot.segment(rng, "idle", (2.0, 6.0), (a, a), a, (0.0, 0.0), 0.0, robot.freq(rng))]


def manoeuvre(robot: _Robot, rng: np.random.Generator) -> list[Segment]:
    """Paired vertical-thrust moves that sweep the lateral offsets through (0, π) both ways.

    A *heave* pair drives both lateral fins at +φ (thrust down) then −φ (up); a *bank* pair
    drives them at opposite offsets (a roll moment) then mirrored. The pairs cancel, so depth
    and roll stay bounded.
    """
    phi = rng.uniform(0.3, math.pi - 0.3)
    a = rng.uniform(0.4, 1.0)
    av = rng.uniform(0.0, 0.5)
    f = robot.freq(rng)
    sign = float(rng.choice([-1.0, 1.0]))
    if rng.uniform() < 0.5:
        pair = [(sign * phi, sign * phi), (-sign * phi, -sign * phi)]
        kind = "heave"
    else:
        pair = [(sign * phi, -sign * phi), (-sign * phi, sign * phi)]
        kind = "bank"
    return [robot.segment(rng, kind, (2.0, 4.0), (a, a), av, off, 0.0, f) for off in pair]


Block = Callable[[_Robot, np.random.Generator], list[Segment]]

BLOCKS: dict[str, Block] = {
    "forward-slow": lambda r, g: forward(r, g, "slow"),
    "forward-cruise": lambda r, g: forward(r, g, "cruise"),
    "forward-fast": lambda r, g: forward(r, g, "fast"),
    "turn-left": lambda r, g: turn(r, g, +1),
    "turn-right": lambda r, g: turn(r, g, -1),
    "reversal": reversal,
    "hover": hover,
    "manoeuvre": manoeuvre,
}
"""The building blocks; every one is also a scenario of its own (the block repeated)."""

MIXED_WEIGHTS: dict[str, float] = {
    "forward-slow": 0.1,
    "forward-cruise": 0.12,
    "forward-fast": 0.1,
    "turn-left": 0.13,
    "turn-right": 0.13,
    "reversal": 0.12,
    "hover": 0.12,
    "manoeuvre": 0.18,
}

SCENARIOS: tuple[str, ...] = (*BLOCKS, "mixed")


def _fit(segments: list[Segment], duration: float) -> tuple[Segment, ...]:
    """Cut the segment list at ``duration`` seconds (the last segment shortened)."""
    out: list[Segment] = []
    total = 0.0
    for seg in segments:
        if total + seg.duration >= duration:
            rest = duration - total
            if rest > 1e-9:
                out.append(
                    Segment(seg.kind, rest, seg.amp, seg.offset, seg.freq, min(seg.ramp, rest))
                )
            break
        out.append(seg)
        total += seg.duration
    return tuple(out)


def make_program(name: str, descriptor: RobotDescriptor, *, duration: float, seed: int) -> Program:
    """A seeded program of ``duration`` seconds: one block repeated, or ``"mixed"``.

    Parameters
    ----------
    name
        One of :data:`SCENARIOS`.
    descriptor
        The robot, for its command ranges.
    duration
        Length [s].
    seed
        Seed of the program's random choices.
    """
    if name not in SCENARIOS:
        raise ValueError(f"unknown scenario {name!r}; known: {', '.join(SCENARIOS)}")
    if duration <= 0:
        raise ValueError(f"duration must be positive, got {duration}")
    robot = _Robot.of(descriptor)
    rng = np.random.default_rng(seed)
    names, weights = list(MIXED_WEIGHTS), np.array(list(MIXED_WEIGHTS.values()))
    segments: list[Segment] = []
    total = 0.0
    while total < duration:
        block = str(rng.choice(names, p=weights / weights.sum())) if name == "mixed" else name
        new = BLOCKS[block](robot, rng)
        segments += new
        total += sum(s.duration for s in new)
    return Program(name=name, seed=seed, segments=_fit(segments, duration))


def steady_program(
    descriptor: RobotDescriptor,
    *,
    duration: float,
    amp: float | tuple[float, ...],
    offset: float | tuple[float, ...] = 0.0,
    freq: float,
    ramp: float = 1.0,
) -> Program:
    """One constant command for every fin (or per fin), reached over ``ramp`` seconds."""
    n = descriptor.n_fins
    amps = (amp,) * n if isinstance(amp, int | float) else tuple(amp)
    offs = (offset,) * n if isinstance(offset, int | float) else tuple(offset)
    seg = Segment("steady", duration, tuple(map(float, amps)), tuple(map(float, offs)), freq, ramp)
    return Program(name="steady", seed=None, segments=(seg,))
