"""Render a run folder's plots and report from its saved files (no retraining).

:func:`render_report` writes ``plots/*.png`` and ``plots/*.svg``, ``report.md`` (referencing
the PNGs) and a self-contained ``report.html`` (PNGs inlined). All are derived files: each
render replaces them, atomically.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from html import escape
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from dadyn.atomic import atomic_write_bytes, atomic_write_text
from dadyn.evaluate import (
    COMPONENTS,
    METRIC_COLUMNS,
    metric_columns,
    present_metric_columns,
    yardsticks_of,
)
from dadyn.export.dead_reckoning import Track
from dadyn.names import file_stem
from dadyn.report import html
from dadyn.report.odometry import (
    FUSED,
    fused_note,
    fused_table_rows,
    nees_table,
    write_dead_reckoning,
)
from dadyn.report.plots import (
    alignment_panels,
    figure_bytes,
    model_color,
    plot_alignment,
    plot_errors,
    plot_predictions,
    plot_training_curves,
    plot_trajectories,
)
from dadyn.report.saved import SavedRun, load_run
from dadyn.report.tables import HEADERS, YARDSTICK_NAMES, cell, markdown_table
from dadyn.report.tracks import (
    TRUE_VELOCITY,
    RecordingTracks,
    label_free_rows,
    odometry_config,
    run_tracks,
)
from dadyn.run_folder import RunFolder

DEFAULT_SMOOTH_S = 2.0

_RC = {"svg.hashsalt": "dadyn"}


@dataclass(frozen=True)
class RenderedPlot:
    """One figure, rendered."""

    name: str
    title: str
    caption: str
    png: bytes
    svg: bytes


def _file_stem(text: str) -> str:
    return file_stem(text, "recording")


def _names(run: SavedRun) -> tuple[str, str]:
    """The source robots (joined by " + " when several) and the target, by config name."""
    cfg = run.config
    sources = [cfg.get("source", {}).get("name", "source")]
    sources += [str(c.get("name")) for c in cfg.get("extra_sources", [])]
    return " + ".join(sources), cfg.get("target", {}).get("name", "target")


def _render(fig: Figure, name: str, title: str, caption: str) -> RenderedPlot:
    png = figure_bytes(fig, "png")
    fig.set_layout_engine("none")
    return RenderedPlot(
        name=name, title=title, caption=caption, png=png, svg=figure_bytes(fig, "svg")
    )


def _stems(recordings: list[str]) -> dict[str, str]:
    """Recording → a file-name stem for its figures, distinct per recording."""
    out: dict[str, str] = {}
    for rid in recordings:
        stem = _file_stem(rid)
        while stem in out.values():
            stem += "_"
        out[rid] = stem
    return out


def _drawn(run: SavedRun, rec: RecordingTracks) -> dict[str, Track]:
    """The tracks a trajectory figure draws: the label-free rows' (every row's when the run
    has none, or its row list cannot be read) and the simulator's, then their fused tracks."""
    free = label_free_rows(run)
    rows = [m for m in rec.tracks if m != TRUE_VELOCITY]
    keep = set(free) & set(rows) if free else set(rows)
    out = {m: t for m, t in rec.tracks.items() if m in keep or m == TRUE_VELOCITY}
    out.update({m + FUSED: r.track for m, r in rec.fused.items() if m in out})
    return out


def _trajectory_plots(
    run: SavedRun, stems: dict[str, str], target: str, tracks: list[RecordingTracks]
) -> list[RenderedPlot]:
    out = []
    for rec in tracks:
        drawn = _drawn(run, rec)
        distance = next(iter(rec.tracks.values())).distance
        truth = (
            ", the simulator's true velocity integrated the same way (at the same samples) in grey"
            if TRUE_VELOCITY in drawn
            else ""
        )
        integrated = [m for m in drawn if m in rec.tracks]
        colors = {m: model_color(m, integrated) for m in integrated}
        colors[TRUE_VELOCITY] = "0.6"
        colors.update({m + FUSED: colors[m] for m in integrated})
        fig = plot_trajectories(
            rec.camera,
            drawn,
            title=f"{target}, test recording {rec.recording}: dead reckoning, "
            f"{distance:.1f} m travelled",
            colors=colors,
            dashed=[m for m in drawn if m.endswith(FUSED)],
        )
        out.append(
            _render(
                fig,
                f"trajectory_{stems.get(rec.recording, _file_stem(rec.recording))}",
                f"Dead-reckoned trajectory, {target} test recording {rec.recording}",
                "Each label-free row's (every row's where the run has none) predicted body "
                "velocity (vx, vy), rotated by the IMU heading (turned to the camera's at the "
                "start) and integrated (forward Euler) from the first camera pose after the "
                "first window end, each prediction held until the next window end; the camera "
                f"poses as black dots{truth}. Dashed: the same estimates through the "
                "fused-odometry filter (docs/odometry.md). Errors: the final and the mean "
                "distance to the camera track, as % of the distance travelled along it "
                "(sampled once a second).",
            )
        )
    return out


def render_plots(
    run: SavedRun,
    *,
    smooth_s: float = DEFAULT_SMOOTH_S,
    tracks: list[RecordingTracks] | None = None,
) -> list[RenderedPlot]:
    """The run's figures as PNG and SVG: alignment, predictions and the dead-reckoned
    trajectory per recording (``tracks``, by default :func:`run_tracks`), curves, errors."""
    tracks = run_tracks(run) if tracks is None else tracks
    if smooth_s <= 0:
        raise ValueError(f"the moving-average window must be positive, got {smooth_s} s")
    source, target = _names(run)
    out: list[RenderedPlot] = []
    with matplotlib.rc_context(_RC):
        panels = alignment_panels(run.embeddings, seed=int(run.manifest.get("seed", 0)))
        out.append(
            _render(
                plot_alignment(panels, source_name=source, target_name=target),
                "alignment_pca",
                "Data distributions before and after alignment",
                f"Test windows of {source} and {target} on the first two principal components "
                "of both robots pooled: "
                + (
                    "the standardised input windows (left) and the encoder's latents (right). "
                    "MMD² (Gaussian kernel, median-heuristic σ) is computed on the drawn "
                    "windows in full dimension; the two values lie in different spaces, each "
                    "with its own σ."
                    if len(panels) > 1
                    else "the standardised input windows (the run trained no autoencoder, so "
                    "there are no latents). MMD² (Gaussian kernel, median-heuristic σ) is "
                    "computed on the drawn windows in full dimension."
                ),
            )
        )
        stems = _stems(run.recordings)
        for rid, stem in stems.items():
            preds = {m: recs[rid] for m, recs in run.predictions.items() if rid in recs}
            truth, true = run.truth(rid), run.true_velocity(rid)
            plot = plot_predictions(
                rid, run.time(rid), truth, preds, window_s=smooth_s, robot=target,
                true_velocity=true,
            )  # fmt: skip
            out.append(
                _render(
                    plot,
                    f"predictions_{stem}",
                    f"Predicted velocity against the labels, {target} test recording {rid}",
                    f"vx, vy and wz of every model over time: raw predictions thin and "
                    f"translucent, a {smooth_s:g} s centred moving average on top"
                    + (
                        ", the labels in black"
                        if truth is not None
                        else ". The run folder holds no labels for this recording "
                        f"(embeddings.npz has no labels/{rid})"
                    )
                    + (", the true velocity grey and dashed." if true is not None else "."),
                )
            )
        out += _trajectory_plots(run, stems, target, tracks)
        out.append(
            _render(
                plot_training_curves(run.histories),
                "training_curves",
                "Training curves",
                "Per-epoch mean of each loss term: the autoencoder's reconstruction, "
                "dynamics, alignment and total loss, and each supervised baseline's MSE "
                "(log scale where all values are positive).",
            )
        )
        out.append(
            _render(
                plot_errors(run.table),
                "errors",
                "Error per component",
                "RMSE (solid) and MAE (hatched) of vx, vy and wz per model on the target's "
                "test recordings, averaged over recordings.",
            )
        )
    return out


def _fmt(value: Any, digits: int = 4) -> str:
    return cell(value, digits)


def _per_recording_rows(frame: pd.DataFrame) -> tuple[list[str], list[list[str]]]:
    cols = ["model", "recording", *present_metric_columns(frame)]
    header = [HEADERS.get(c, c) for c in cols]
    rows = [[_fmt(r[c]) for c in cols] for _, r in frame.iterrows()]
    return header, rows


def _results_rows(
    frame: pd.DataFrame, yardstick: str = "labels"
) -> tuple[list[str], list[list[str]]]:
    cols = metric_columns(yardstick)
    return ["Model", *(HEADERS[c] for c in cols)], [
        [str(r["model"]), *(cell(r[c]) for c in cols)] for _, r in frame.iterrows()
    ]


def _manifest_rows(run: SavedRun) -> list[tuple[str, str]]:
    man = run.manifest
    rows = [
        ("created", str(man.get("created", "unknown"))),
        ("git revision", str(man.get("git_revision") or "unknown (not a git checkout)")),
        ("seed", str(man.get("seed", "unknown"))),
        ("platform", str(man.get("platform", "unknown"))),
        *_scaling_rows(run),
    ]
    wall = man.get("wall_time_s", run.results.get("wall_time_s"))
    if isinstance(wall, int | float):
        rows.append(("wall time", f"{wall:.1f} s"))
    for pkg, ver in (man.get("versions") or {}).items():
        rows.append((f"version: {pkg}", str(ver or "not installed")))
    for model, stats in run.diagnostics.items():
        rows += [(f"{model}: {key}", _fmt(value, 4)) for key, value in stats.items()]
    return rows


def _md_table(header: list[str], rows: list[list[str]], *, numeric_from: int | None = None) -> str:
    def cell(text: str) -> str:
        return text.replace("|", "\\|")

    first = len(header) if numeric_from is None else numeric_from
    rule = "|" + "---|" * first + "---:|" * (len(header) - first)
    lines = ["| " + " | ".join(cell(h) for h in header) + " |", rule]
    lines += ["| " + " | ".join(cell(c) for c in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def _title(run: SavedRun) -> str:
    cfg = run.config
    source, target = _names(run)
    aligner = cfg.get("aligner", {}).get("name", "?")
    encoder = cfg.get("encoder", {}).get("name", "?")
    return (
        f"{source} → {target}, aligner {aligner}, encoder {encoder}, scaler {_scaler(run)}, "
        f"seed {run.manifest.get('seed', '?')}"
    )


def _scaler(run: SavedRun) -> str:
    """The run's scaler (runs older than the scaler component read as their equivalent)."""
    from dadyn.experiment import ExperimentConfig

    try:
        return ExperimentConfig.model_validate(run.config).scaler.name
    except ValueError:
        return "?"


def _scaling_rows(run: SavedRun) -> list[tuple[str, str]]:
    scaling = (run.results.get("dataset") or {}).get("scaling") or {}
    params = (scaling.get("scaler") or {}).get("params") or {}
    rows = [("scaler", _scaler(run) + "".join(f", {k}={v}" for k, v in params.items()))]
    for role in ("source", "target"):
        label = (scaling.get(role) or {}).get("label_scale")
        if label is not None:
            rows.append((f"{role} label scale (vx, vy, wz)", ", ".join(_fmt(v) for v in label)))
    return rows


def _results_note(run: SavedRun) -> str:
    n = len(run.recordings)
    return (
        f"RMSE and MAE on the target's test recordings, averaged over {n} recording"
        f"{'s' if n != 1 else ''} (m/s for vx, vy; rad/s for wz)."
    )


def _track_cell(track: Track | None) -> str:
    return "—" if track is None else f"{track.final_error_pct:.1f} / {track.mean_error_pct:.1f}"


def dead_reckoning_table(
    run: SavedRun, tracks: list[RecordingTracks]
) -> tuple[list[str], list[list[str]]]:
    """The dead-reckoning errors: one row per model (and the simulator's true velocity), its
    final / mean position error [% of distance travelled] per recording and their means."""
    free = label_free_rows(run)
    models = list(dict.fromkeys(m for rec in tracks for m in rec.tracks))
    header = [
        "Model",
        "target labels",
        *(f"{rec.recording} final / mean %" for rec in tracks),
        "mean final / mean %",
    ]
    rows = []
    for m in models:
        found = [rec.tracks.get(m) for rec in tracks]
        done = [t for t in found if t is not None]
        labels = (
            "—" if m == TRUE_VELOCITY else "?" if free is None else "no" if m in free else "yes"
        )
        mean = (
            f"{np.mean([t.final_error_pct for t in done]):.1f} / "
            f"{np.mean([t.mean_error_pct for t in done]):.1f}"
        )
        rows.append([m, labels, *(_track_cell(t) for t in found), mean])
    return header, rows + fused_table_rows(tracks, {r[0]: r[1] for r in rows})


def _dead_reckoning_note(run: SavedRun, tracks: list[RecordingTracks]) -> str:
    travelled = ", ".join(
        f"{rec.recording} {next(iter(rec.tracks.values())).distance:.1f} m" for rec in tracks
    )
    return (
        "Each row's predictions (held from one window end to the next) and the IMU heading "
        "integrated into a planar track from the first camera pose after the first window "
        "end: final and mean distance to the camera track, as % of the distance travelled "
        f"along it ({travelled}). Target labels: whether the row was fitted on any."
        + (" " + fused_note(odometry_config(run)) if any(rec.fused for rec in tracks) else "")
    )


def _yardstick_tables(run: SavedRun) -> list[tuple[str, str, str]]:
    """(heading, note, yardstick) of each table beyond the labels' that the run scored."""
    noted = run.results.get("scored_recordings") or {}
    n = len(run.recordings)
    out = []
    for y in yardsticks_of(run.table):
        if y == "labels":
            continue
        k = noted.get(y, n)
        out.append(
            (
                f"Against the {YARDSTICK_NAMES[y]}",
                f"The same predictions scored against the {YARDSTICK_NAMES[y]} "
                f"({'clean_*' if y == 'clean' else 'true_*'} columns) on the same windows, "
                f"on {k} of {n} test recording{'s' if n != 1 else ''}.",
                y,
            )
        )
    return out


def noise_floor_rows(run: SavedRun) -> tuple[list[str], list[list[str]]]:
    """The label-noise floor: per robot and yardstick, the labels' RMSE against it (the
    error of an estimate that reproduced the labels exactly)."""
    floor = run.results.get("label_noise_floor") or {}
    header = ["robot", "labels against", "RMSE vx", "RMSE vy", "RMSE wz"]
    names = dict(zip(("source", "target"), _names(run), strict=True))
    rows = [
        [names[role], YARDSTICK_NAMES.get(y, y), *(cell(m.get(f"rmse_{c}")) for c in COMPONENTS)]
        for role in ("target", "source")
        for y, m in (floor.get(role) or {}).items()
        if m
    ]
    return header, rows


_NOISE_NOTE = (
    "How far the labels themselves are from each other yardstick on the test recordings: "
    "an estimate that reproduced the labels exactly would score this against it, so "
    "differences between rows below these figures are partly the labels' noise."
)


def report_markdown(
    run: SavedRun, plots: list[RenderedPlot], tracks: list[RecordingTracks] | None = None
) -> str:
    """``report.md``: results, dead reckoning (``tracks``, by default :func:`run_tracks`),
    plots (linked PNGs under ``plots/``), config and manifest."""
    tracks = run_tracks(run) if tracks is None else tracks
    parts = [
        f"# Run report: {_title(run)}\n",
        "## Results\n",
        _results_note(run) + "\n",
        markdown_table(run.table),
    ]
    for heading, note, y in _yardstick_tables(run):
        parts += [f"### {heading}\n", note + "\n", markdown_table(run.table, yardstick=y)]
    header, rows = noise_floor_rows(run)
    if rows:
        parts += [
            "### Label-noise floor\n",
            _NOISE_NOTE + "\n",
            _md_table(header, rows, numeric_from=2),
        ]
    if not run.per_recording.empty:
        parts += [
            "### Per recording\n",
            _md_table(*_per_recording_rows(run.per_recording), numeric_from=2),
        ]
    if tracks:
        parts += [
            "### Dead reckoning\n",
            _dead_reckoning_note(run, tracks) + "\n",
            _md_table(*dead_reckoning_table(run, tracks), numeric_from=2),
        ]
        header, rows = nees_table(tracks)
        if rows:
            parts.append(_md_table(header, rows, numeric_from=1))
    parts.append("## Plots\n")
    for p in plots:
        parts += [
            f"### {p.title}\n",
            f"![{p.title}]({RunFolder.PLOTS}/{p.name}.png)\n",
            f"{p.caption} ([SVG]({RunFolder.PLOTS}/{p.name}.svg))\n",
        ]
    parts += [
        "## Config\n",
        "```json\n" + json.dumps(run.config, indent=2) + "\n```\n",
        "## Manifest\n",
        _md_table(["field", "value"], [list(r) for r in _manifest_rows(run)]),
    ]
    return "\n".join(parts)


def report_html(
    run: SavedRun, plots: list[RenderedPlot], tracks: list[RecordingTracks] | None = None
) -> str:
    """``report.html``: the same content as ``report.md``, with every image inlined."""
    tracks = run_tracks(run) if tracks is None else tracks
    header, rows = _results_rows(run.table)
    numeric = [False] + [True] * len(METRIC_COLUMNS)
    body = [
        f"<h1>Run report: {escape(_title(run))}</h1>",
        "<h2>Results</h2>",
        f"<p>{escape(_results_note(run))}</p>",
        html.table(header, rows, numeric=numeric),
    ]
    for heading, note, y in _yardstick_tables(run):
        header, rows = _results_rows(run.table, y)
        body += [f"<h3>{escape(heading)}</h3>", f"<p>{escape(note)}</p>"]
        body.append(html.table(header, rows, numeric=numeric))
    header, rows = noise_floor_rows(run)
    if rows:
        body += ["<h3>Label-noise floor</h3>", f"<p>{escape(_NOISE_NOTE)}</p>"]
        body.append(html.table(header, rows, numeric=[False, False, True, True, True]))
    if not run.per_recording.empty:
        header, rows = _per_recording_rows(run.per_recording)
        body += [
            "<h3>Per recording</h3>",
            html.table(header, rows, numeric=[False, False] + [True] * (len(header) - 2)),
        ]
    if tracks:
        header, rows = dead_reckoning_table(run, tracks)
        body += [
            "<h3>Dead reckoning</h3>",
            f"<p>{escape(_dead_reckoning_note(run, tracks))}</p>",
            html.table(header, rows, numeric=[False, False] + [True] * (len(header) - 2)),
        ]
        header, rows = nees_table(tracks)
        if rows:
            body.append(html.table(header, rows, numeric=[False] + [True] * (len(header) - 1)))
    body.append("<h2>Plots</h2>")
    for p in plots:
        body += [f"<h3>{escape(p.title)}</h3>", html.figure(p.png, alt=p.title, caption=p.caption)]
    body += [
        "<h2>Config</h2>",
        html.pre(json.dumps(run.config, indent=2)),
        "<h2>Manifest</h2>",
        html.table(["field", "value"], [list(r) for r in _manifest_rows(run)]),
    ]
    return html.page(f"dadyn run report: {_title(run)}", body)


def render_run(
    run: SavedRun, *, out: Path | None = None, smooth_s: float = DEFAULT_SMOOTH_S
) -> list[Path]:
    """Write the plots and both reports of ``run`` into ``out`` (its own folder by default).

    Returns
    -------
    list[Path]
        Every file written: the reports first, then the plots.
    """
    out = run.path if out is None else out
    tracks = run_tracks(run)
    plots = render_plots(run, smooth_s=smooth_s, tracks=tracks)
    folder = RunFolder(out)
    plot_dir = folder.plots_dir
    plot_dir.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for p in plots:
        written.append(atomic_write_bytes(plot_dir / f"{p.name}.png", p.png, force=True))
        written.append(atomic_write_bytes(plot_dir / f"{p.name}.svg", p.svg, force=True))
    md = atomic_write_text(folder.report_md, report_markdown(run, plots, tracks), force=True)
    page = atomic_write_text(folder.report_html, report_html(run, plots, tracks), force=True)
    if any(rec.fused for rec in tracks):
        config = odometry_config(run)
        md_page = [md, page, write_dead_reckoning(out, tracks, label_free_rows(run), config)]
        return [*md_page, *written]
    return [md, page, *written]


def render_report(run_dir: Path | str, *, smooth_s: float = DEFAULT_SMOOTH_S) -> list[Path]:
    """Re-render a run folder's plots and reports from its saved files.

    Raises
    ------
    RunFolderError
        The folder lacks (or cannot read) a file the report needs; the message names it.
    """
    return render_run(load_run(run_dir), smooth_s=smooth_s)
