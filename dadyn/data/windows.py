"""Windows over recordings: ``x_t``, the next window ``x_{t+1}``, the action ``a_t``, the label.

A :class:`WindowSet` keeps each recording's samples once, in one contiguous (N × F) tensor, and
the start index of every window; windows are strided views of it
(:meth:`WindowSet.view`), and a batch gathers only the windows it needs.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
import torch

from dadyn.data.window_config import WindowConfig
from dadyn.errors import DadynError


@dataclass
class WindowSet:
    """All windows of one robot in one split.

    Attributes
    ----------
    samples
        Scaled features of the split's recordings, concatenated (N × F).
    actions
        Per-sample actions (N × A): the fin part of ``samples``.
    targets
        Per-sample labels (N × 3), NaN where unknown.
    starts
        Start index of every window (W,) into ``samples``.
    recording
        Index into ``recording_ids`` of each window (W,).
    references
        Yardstick name (``"clean"``, ``"truth"``) → per-sample (N × 3) values of vx, vy, wz
        that the run scores against besides the labels, NaN where unknown; never trained on.
    """

    samples: torch.Tensor
    actions: torch.Tensor
    targets: torch.Tensor
    starts: torch.Tensor
    recording: torch.Tensor
    recording_ids: list[str]
    domain: int
    config: WindowConfig
    times: torch.Tensor | None = None
    references: dict[str, torch.Tensor] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.starts.shape[0])

    @property
    def n_features(self) -> int:
        return int(self.samples.shape[1])

    @property
    def action_dim(self) -> int:
        return int(self.actions.shape[1])

    def view(self) -> torch.Tensor:
        """Every window position over ``samples`` as a strided view (no copy): (N−T+1, T, F)."""
        return self.samples.unfold(0, self.config.length, 1).transpose(1, 2)

    def _gather(self, source: torch.Tensor, starts: torch.Tensor) -> torch.Tensor:
        offsets = torch.arange(self.config.length)
        return source[starts[:, None] + offsets[None, :]]

    def x(self, idx: torch.Tensor | slice = slice(None)) -> torch.Tensor:
        """Windows ``x_t`` (B × T × F)."""
        return self._gather(self.samples, self.starts[idx])

    def x_next(self, idx: torch.Tensor | slice = slice(None)) -> torch.Tensor:
        """The next windows ``x_{t+1}``, ``horizon`` samples later (B × T × F)."""
        return self._gather(self.samples, self.starts[idx] + self.config.horizon)

    def action(self, idx: torch.Tensor | slice = slice(None)) -> torch.Tensor:
        """``a_t``: the mean command over the samples between the ends of x_t and x_{t+1}."""
        first = self.starts[idx] + self.config.length
        steps = torch.arange(self.config.horizon)
        return self.actions[first[:, None] + steps[None, :]].mean(dim=1)

    def y(self, idx: torch.Tensor | slice = slice(None)) -> torch.Tensor:
        """Labels at each window's last sample (B × 3): a causal estimate."""
        return self.targets[self.starts[idx] + self.config.length - 1]

    def reference(self, name: str, idx: torch.Tensor | slice = slice(None)) -> torch.Tensor:
        """A yardstick's values at each window's last sample (B × 3), as :meth:`y`."""
        return self.references[name][self.starts[idx] + self.config.length - 1]

    def t(self, idx: torch.Tensor | slice = slice(None)) -> torch.Tensor:
        """Time stamp [s] of each window's last sample (its label's time)."""
        if self.times is None:
            raise ValueError("this window set was built without time stamps")
        return self.times[self.starts[idx] + self.config.length - 1]

    def labelled(self) -> WindowSet:
        """The windows whose label is known (all three components finite)."""
        keep = torch.isfinite(self.y()).all(dim=1)
        return self.subset(keep)

    def subset(self, keep: torch.Tensor) -> WindowSet:
        """The windows selected by a boolean mask or an index tensor."""
        return dataclasses.replace(self, starts=self.starts[keep], recording=self.recording[keep])

    def by_recording(self) -> dict[str, WindowSet]:
        """One set per recording, in recording order."""
        return {
            rid: self.subset(self.recording == k)
            for k, rid in enumerate(self.recording_ids)
            if bool((self.recording == k).any())
        }


def make_window_set(
    samples: list[np.ndarray],
    targets: list[np.ndarray],
    recording_ids: list[str],
    *,
    action_columns: slice,
    domain: int,
    config: WindowConfig,
    times: list[np.ndarray] | None = None,
    references: dict[str, list[np.ndarray]] | None = None,
) -> WindowSet:
    """Concatenate recordings and index every window that stays inside its own recording.

    A window and its next window (``horizon`` later) must both end inside the recording, so no
    window spans two runs. ``references`` maps a yardstick's name to one (n × 3) array per
    recording (NaN where unknown), as ``targets``.
    """
    if not samples:
        raise ValueError("no recordings to cut windows from")
    starts: list[np.ndarray] = []
    which: list[np.ndarray] = []
    offset = 0
    span = config.length + config.horizon
    for k, (s, rid) in enumerate(zip(samples, recording_ids, strict=True)):
        n = len(s)
        if n < span:
            raise DadynError(
                f"recording {rid!r} has {n} samples, fewer than one window plus horizon ({span})"
            )
        local = np.arange(0, n - span + 1, config.stride)
        starts.append(local + offset)
        which.append(np.full(len(local), k))
        offset += n
    all_samples = torch.from_numpy(np.concatenate(samples).astype(np.float32))
    return WindowSet(
        samples=all_samples,
        actions=all_samples[:, action_columns],
        targets=torch.from_numpy(np.concatenate(targets).astype(np.float32)),
        starts=torch.from_numpy(np.concatenate(starts)).long(),
        recording=torch.from_numpy(np.concatenate(which)).long(),
        recording_ids=list(recording_ids),
        domain=domain,
        config=config,
        times=None if times is None else torch.from_numpy(np.concatenate(times)),
        references={
            name: torch.from_numpy(np.concatenate(arrays).astype(np.float32))
            for name, arrays in (references or {}).items()
        },
    )


@dataclass(frozen=True)
class LabelSegment:
    """A contiguous stretch of one recording whose whole windows keep their labels.

    ``start``/``stop`` index the recording's own samples (``stop`` exclusive); ``t_start`` and
    ``t_end`` are the time stamps [s] of its first and last sample.
    """

    recording: str
    start: int
    stop: int
    t_start: float
    t_end: float
    windows: int

    def as_dict(self) -> dict[str, object]:
        return {
            "recording": self.recording,
            "start_s": self.t_start,
            "end_s": self.t_end,
            "samples": self.stop - self.start,
            "windows": self.windows,
        }


def _recording_bounds(ws: WindowSet) -> list[tuple[int, int]]:
    """(first, stop) sample of each recording in ``ws.samples``: a split's set, as
    :func:`make_window_set` cuts it, has a window at each recording's first sample."""
    firsts = [int(ws.starts[ws.recording == k].min()) for k in range(len(ws.recording_ids))]
    stops = [*firsts[1:], int(ws.samples.shape[0])]
    return list(zip(firsts, stops, strict=True))


def sample_rate(ws: WindowSet) -> float:
    """Samples per second, from the median step of the time stamps inside recordings."""
    if ws.times is None:
        raise ValueError("this window set was built without time stamps")
    steps = torch.diff(ws.times)
    return float(1.0 / steps[steps > 0].median())


def label_budget(
    ws: WindowSet, minutes: float | None, *, seed: int | tuple[int, ...], name: str = "target"
) -> tuple[WindowSet, list[LabelSegment]]:
    """A copy of ``ws`` whose labels are kept only on ``minutes`` of contiguous recording.

    The budget is ``⌊minutes · 60 · rate⌋`` samples. Recordings are taken in an order drawn
    from ``seed``: whole while the rest of the budget covers one, then one segment of what
    is left, starting at a window start drawn from ``seed``. A window keeps its label only when
    all its samples lie inside a segment (whole windows only); every other label is NaN, so
    :meth:`WindowSet.labelled` drops those windows while their inputs stay in the set.
    ``None``, or more minutes than ``ws`` holds, keeps every label (one segment per recording).

    Raises
    ------
    ValueError
        A negative budget, or a positive one shorter than one window (naming ``name`` and the
        window length).
    """
    bounds = _recording_bounds(ws)
    length = ws.config.length
    rate = sample_rate(ws)
    if minutes is not None and minutes < 0:
        raise DadynError(f"{name}: the label budget must be ≥ 0 minutes, got {minutes}")
    total = sum(b - a for a, b in bounds)
    budget = total if minutes is None else min(math.floor(minutes * 60 * rate + 1e-6), total)
    if 0 < budget < length:
        raise DadynError(
            f"{name}: a label budget of {minutes} min is {budget} samples, shorter than one "
            f"window ({length} samples, {length / rate:.2f} s); give at least that, or 0"
        )
    rng = np.random.default_rng(seed)
    order = rng.permutation(len(bounds)) if budget < total else np.arange(len(bounds))
    spans: list[tuple[int, int, int]] = []
    left = budget
    for k in order.tolist():
        first, stop = bounds[k]
        n = stop - first
        if left <= 0:
            break
        if left >= n:
            spans.append((k, 0, n))
            left -= n
            continue
        local = (ws.starts[ws.recording == k] - first).numpy()
        allowed = local[local + left <= n]
        at = int(allowed[rng.integers(len(allowed))]) if len(allowed) else 0
        spans.append((k, at, at + left))
        left = 0
    return _keep_spans(ws, bounds, sorted(spans))


def _keep_spans(
    ws: WindowSet, bounds: list[tuple[int, int]], spans: list[tuple[int, int, int]]
) -> tuple[WindowSet, list[LabelSegment]]:
    """``ws`` with labels only on the windows wholly inside ``spans`` (recording, start, stop)."""
    length = ws.config.length
    keep = torch.zeros(len(ws), dtype=torch.bool)
    segments: list[LabelSegment] = []
    assert ws.times is not None
    for k, a, b in spans:
        first = bounds[k][0]
        local = ws.starts - first
        inside = (ws.recording == k) & (local >= a) & (local + length <= b)
        keep |= inside
        segments.append(
            LabelSegment(
                recording=ws.recording_ids[k],
                start=a,
                stop=b,
                t_start=float(ws.times[first + a]),
                t_end=float(ws.times[first + b - 1]),
                windows=int(inside.sum()),
            )
        )
    targets = torch.full_like(ws.targets, float("nan"))
    rows = ws.starts[keep] + length - 1
    targets[rows] = ws.targets[rows]
    return dataclasses.replace(ws, targets=targets), segments
