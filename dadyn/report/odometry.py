"""The run report's fused odometry: the filter's rows of the dead-reckoning table, its NEES
table and ``dead_reckoning.json`` (docs/odometry.md).

``dead_reckoning.json``::

    {"rows": {ROW: {"label_free": bool | null,
                    "recordings": {REC: {"integrated": {"final_pct", "mean_pct"},
                                         "fused": {"final_pct", "mean_pct", "nees_in_band"}}}}},
     "summary": {ROW: {"integrated" | "fused": {"final_pct", "mean_pct"}}},
     "distance_m": {REC: m}, "nees_band": [lo, hi], "filter": {the filter's figures}}

``summary`` holds the means over the test recordings (a fused summary also the lowest NEES
fraction of its recordings, ``nees_in_band_min``); ``null`` where a value is not finite.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from dadyn.atomic import atomic_write_text
from dadyn.export.dead_reckoning import Track
from dadyn.odometry import NEES_BAND, OdometryConfig
from dadyn.report.tracks import GYRO_ONLY, TRUE_VELOCITY, RecordingTracks
from dadyn.run_folder import RunFolder

FUSED = " (fused)"
"""The suffix of a fused track's name in the table and the figures."""


def _num(x: float) -> float | None:
    return round(float(x), 4) if math.isfinite(x) else None


def _errors(track: Track) -> dict[str, float | None]:
    return {"final_pct": _num(track.final_error_pct), "mean_pct": _num(track.mean_error_pct)}


def _names(tracks: list[RecordingTracks]) -> list[str]:
    seen = dict.fromkeys(m for rec in tracks for m in [*rec.tracks, *rec.fused])
    return [m for m in seen if m not in (TRUE_VELOCITY, GYRO_ONLY)] + [
        m for m in (TRUE_VELOCITY, GYRO_ONLY) if m in seen
    ]


def _mean(values: list[float | None]) -> float | None:
    v = [x for x in values if x is not None]
    return _num(float(np.mean(v))) if v else None


def dead_reckoning_summary(
    tracks: list[RecordingTracks], free: list[str] | None, config: OdometryConfig
) -> dict[str, Any]:
    """The content of ``dead_reckoning.json`` (the module docstring)."""
    rows: dict[str, Any] = {}
    summary: dict[str, Any] = {}
    for m in _names(tracks):
        recs: dict[str, Any] = {}
        for rec in tracks:
            entry: dict[str, Any] = {}
            if m in rec.tracks:
                entry["integrated"] = _errors(rec.tracks[m])
            if m in rec.fused:
                res = rec.fused[m]
                entry["fused"] = {**_errors(res.track), "nees_in_band": _num(res.nees_in_band)}
            if entry:
                recs[rec.recording] = entry
        label_free = None if free is None or m in (TRUE_VELOCITY, GYRO_ONLY) else m in free
        rows[m] = {"label_free": label_free, "recordings": recs}
        summary[m] = {}
        for kind in ("integrated", "fused"):
            got = [e[kind] for e in recs.values() if kind in e]
            if got:
                summary[m][kind] = {
                    k: _mean([g[k] for g in got]) for k in ("final_pct", "mean_pct")
                }
        if "fused" in summary[m]:
            nees = [e["fused"]["nees_in_band"] for e in recs.values() if "fused" in e]
            known = [x for x in nees if x is not None]
            summary[m]["fused"]["nees_in_band_min"] = min(known) if known else None
    distance = {rec.recording: _num(next(iter(rec.tracks.values())).distance) for rec in tracks}
    return {
        "rows": rows,
        "summary": summary,
        "distance_m": distance,
        "nees_band": list(NEES_BAND),
        "filter": config.model_dump(mode="json"),
    }


def write_dead_reckoning(
    out: Path, tracks: list[RecordingTracks], free: list[str] | None, config: OdometryConfig
) -> Path:
    """``out/dead_reckoning.json``, written atomically."""
    content = dead_reckoning_summary(tracks, free, config)
    return atomic_write_text(
        RunFolder(out).dead_reckoning, json.dumps(content, indent=2) + "\n", force=True
    )


def fused_table_rows(tracks: list[RecordingTracks], labels: dict[str, str]) -> list[list[str]]:
    """The dead-reckoning table's fused rows (``ROW (fused)``), cells as the integrated rows'."""
    out = []
    for m in _names([RecordingTracks(r.recording, r.camera, {}, r.fused) for r in tracks]):
        found = [rec.fused[m].track if m in rec.fused else None for rec in tracks]
        done = [t for t in found if t is not None]
        cells = [
            "—" if t is None else f"{t.final_error_pct:.1f} / {t.mean_error_pct:.1f}" for t in found
        ]
        mean = (
            f"{np.mean([t.final_error_pct for t in done]):.1f} / "
            f"{np.mean([t.mean_error_pct for t in done]):.1f}"
        )
        out.append([m + FUSED, labels.get(m, "—"), *cells, mean])
    return out


def nees_table(tracks: list[RecordingTracks]) -> tuple[list[str], list[list[str]]]:
    """Each fused track's fraction of samples with a position NEES in the χ²₂ 95 % band."""
    header = ["Fused track", *(f"{rec.recording} NEES in band %" for rec in tracks)]
    rows = []
    for m in _names([RecordingTracks(r.recording, r.camera, {}, r.fused) for r in tracks]):
        cells = [
            f"{100 * rec.fused[m].nees_in_band:.0f}" if m in rec.fused else "—" for rec in tracks
        ]
        rows.append([m + FUSED, *cells])
    return header, rows


def fused_note(config: OdometryConfig) -> str:
    """What the fused rows are, for the report."""
    fixes = (
        "no position fixes"
        if config.fix_every is None
        else f"a camera fix every {config.fix_every:g} s"
    )
    return (
        "Fused rows: the same estimates (at the window ends, not held) through the "
        "fused-odometry filter (docs/odometry.md: an EKF over the estimate with a fixed std "
        f"of {config.velocity_std:g} m/s and a slow error of {config.velocity_bias_std:g} m/s, "
        "the gyro's heading rate with its bias, depth by pressure; the sensor figures from "
        f"the target's descriptor; {fixes}). '{GYRO_ONLY}': the filter without any velocity "
        "update, its position held at the start, so its error is the distance from the start. "
        f"NEES: the position's against the camera, inside [{NEES_BAND[0]:.3f}, "
        f"{NEES_BAND[1]:.2f}] for a consistent filter at 95 % of the samples."
    )
