"""The ``dadyn`` command line: a thin Typer layer over the library."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from dadyn import __version__
from dadyn.registry import AUTOLOAD_ENV, GROUPS, PluginError, autoload_enabled, registry

if TYPE_CHECKING:
    from dadyn.robot import RobotDescriptor

app = typer.Typer(
    name="dadyn",
    help="Transfer learned dynamics models between morphologically similar robots.",
    no_args_is_help=True,
    add_completion=False,
)
plugins_app = typer.Typer(help="List, inspect and check plugins.", no_args_is_help=True)
robots_app = typer.Typer(help="Inspect robot descriptors.", no_args_is_help=True)
recordings_app = typer.Typer(help="Check canonical recordings.", no_args_is_help=True)
app.add_typer(plugins_app, name="plugins")
app.add_typer(robots_app, name="robots")
app.add_typer(recordings_app, name="recordings")

console = Console()


def fail(message: str, code: int = 1) -> typer.Exit:
    """Print ``message`` as an error on stderr and return the exit to raise."""
    typer.echo(f"error: {message}", err=True)
    return typer.Exit(code)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"dadyn {__version__}")
        raise typer.Exit()


@app.callback()
def _main(
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True, help="Print the version."),
    ] = False,
) -> None:
    """dadyn: domain-adapted dynamics for robot siblings."""


@plugins_app.command("list")
def plugins_list(
    group: Annotated[
        str | None, typer.Argument(help=f"One of: {', '.join(GROUPS)}. All when omitted.")
    ] = None,
) -> None:
    """List installed plugins without importing them."""
    try:
        groups = [registry(group).kind] if group else list(GROUPS)
    except PluginError as exc:
        raise fail(str(exc)) from None
    table = Table(title="dadyn plugins")
    for col in ("group", "name", "distribution", "version", "target"):
        table.add_column(col)
    for g in groups:
        for info in registry(g).infos():
            dist = info.distribution or "(in memory)"
            table.add_row(g, info.name, dist, info.version, info.target)
    console.print(table)
    if not autoload_enabled():
        console.print(f"[yellow]entry-point discovery is off ({AUTOLOAD_ENV} is set)[/]")


def _find_group(name: str, group: str | None) -> str:
    if group:
        return registry(group).kind
    hits = [g for g in GROUPS if name in registry(g).names()]
    if len(hits) == 1:
        return hits[0]
    if len(hits) > 1:
        raise PluginError(f"{name!r} names plugins in {', '.join(hits)}; pass --group")
    everything = sorted({n for g in GROUPS for n in registry(g).names()})
    import difflib

    close = difflib.get_close_matches(name, everything, n=1, cutoff=0.6)
    hint = f". Did you mean {close[0]!r}?" if close else ""
    raise PluginError(
        f"unknown plugin {name!r}; installed: {', '.join(everything) or 'none'}{hint}"
    )


@plugins_app.command("show")
def plugins_show(
    name: Annotated[str, typer.Argument(help="Plugin name.")],
    group: Annotated[str | None, typer.Option(help="Plugin group, when a name is shared.")] = None,
) -> None:
    """Import one plugin and show its class, documentation and Config."""
    try:
        kind = _find_group(name, group)
        cls = registry(kind).load(name)
    except PluginError as exc:
        raise fail(str(exc)) from None
    info = next(i for i in registry(kind).infos() if i.name == name)
    console.print(f"[bold]{name}[/] ({kind}) — {cls.__module__}.{cls.__qualname__}")
    console.print(f"distribution: {info.distribution or '(in memory)'} {info.version}")
    doc = (cls.__doc__ or "").strip().split("\n\n")[0]
    if doc:
        console.print(doc)
    table = Table(title=f"{cls.Config.__name__} parameters")
    for col in ("parameter", "type", "default", "description"):
        table.add_column(col)
    for field_name, field in cls.Config.model_fields.items():
        default = "(required)" if field.is_required() else repr(field.get_default())
        ann = getattr(field.annotation, "__name__", str(field.annotation))
        table.add_row(field_name, ann, default, field.description or "")
    console.print(table)


@plugins_app.command("doctor")
def plugins_doctor() -> None:
    """Import every plugin and report those that are broken (exit 1 if any)."""
    table = Table(title="dadyn plugins doctor")
    for col in ("group", "name", "distribution", "status"):
        table.add_column(col)
    broken: list[str] = []
    for g in GROUPS:
        for status in registry(g).doctor():
            info = status.info
            table.add_row(
                g,
                info.name,
                info.distribution or "(in memory)",
                "[green]ok[/]" if status.ok else "[red]broken[/]",
            )
            if not status.ok:
                broken.append(status.error)
    console.print(table)
    if not autoload_enabled():
        console.print(f"[yellow]entry-point discovery is off ({AUTOLOAD_ENV} is set)[/]")
    for err in broken:
        typer.echo(f"broken: {err}", err=True)
    if broken:
        raise typer.Exit(1)
    console.print("all plugins load")


def load_descriptor(name: str) -> RobotDescriptor:
    """The descriptor of the robot plugin ``name``."""
    robot = registry("robots").create(name)
    return robot.descriptor()


def _fmt_vec(v: tuple[float, ...]) -> str:
    return "(" + ", ".join(f"{c:.3g}" for c in v) + ")"


def _fmt_range(r: tuple[float, float]) -> str:
    return f"[{r[0]:.3g}, {r[1]:.3g}]"


@robots_app.command("show")
def robots_show(
    name: Annotated[str, typer.Argument(help="Robot plugin name.")],
    vs: Annotated[str | None, typer.Option("--vs", help="Show scale ratios against it.")] = None,
) -> None:
    """Show a robot's descriptor, and its scale ratios against another robot."""
    try:
        d = load_descriptor(name)
        other = load_descriptor(vs) if vs else None
    except PluginError as exc:
        raise fail(str(exc)) from None
    body = Table(title=f"{d.name}: {d.description}")
    body.add_column("figure")
    body.add_column("value", justify="right")
    for label, value in (
        ("mass [kg]", f"{d.mass:g}"),
        ("length [m]", f"{d.length:g}"),
        ("hull diameter [m]", f"{d.hull_diameter:g}"),
        ("fins", str(d.n_fins)),
        ("sample rate [Hz]", f"{d.sample_rate:g}"),
    ):
        body.add_row(escape(label), value)
    console.print(body)
    geometry = Table(title="fins: geometry (body frame x fwd, y left, z up)")
    for col in ("fin", "role", "root [m]", "shaft", "thrust ref", "S [m²]", "L_f [m]", "c [m]"):
        geometry.add_column(escape(col), no_wrap=True)
    commands = Table(title="fins: command ranges")
    for col in ("fin", "amplitude A [rad]", "offset φc [rad]", "frequency f [Hz]"):
        commands.add_column(escape(col), no_wrap=True)
    for f in d.fins:
        geometry.add_row(
            f.name,
            f.role,
            _fmt_vec(f.position),
            _fmt_vec(f.shaft_axis),
            _fmt_vec(f.reference_direction),
            f"{f.area:g}",
            f"{f.length:g}",
            f"{f.chord:.3g}",
        )
        commands.add_row(
            f.name,
            escape(_fmt_range(f.amplitude_range)),
            escape(_fmt_range(f.offset_range)),
            escape(_fmt_range(f.frequency_range)),
        )
    console.print(geometry)
    console.print(commands)
    sensors = Table(title="sensors")
    for col in ("sensor", "figure", "value", "meaning"):
        sensors.add_column(col)
    for label, spec in (
        ("IMU", d.sensors.imu),
        ("pressure", d.sensors.pressure),
        ("camera", d.sensors.camera),
    ):
        for key, field in type(spec).model_fields.items():
            v = getattr(spec, key)
            shown = f"{v:.3g}" if isinstance(v, float) else str(v)
            sensors.add_row(label, key, escape(shown), escape(field.description or ""))
            label = ""
    console.print(sensors)
    if other is not None:
        ratios = d.scale_ratios(other)
        table = Table(title=f"scale ratios {d.name} / {other.name}")
        table.add_column("ratio")
        table.add_column("value", justify="right")
        for label, value in (
            ("length", ratios.length),
            ("hull diameter", ratios.diameter),
            ("fin area", ratios.fin_area),
            ("fin length", ratios.fin_length),
            ("mass", ratios.mass),
        ):
            table.add_row(label, f"{value:.2f}")
        console.print(table)


@recordings_app.command("validate")
def recordings_validate(
    paths: Annotated[list[Path], typer.Argument(help="Recording files or folders of them.")],
    robot: Annotated[
        str | None, typer.Option(help="Check against this robot (default: the sidecar's).")
    ] = None,
) -> None:
    """Validate canonical recordings (CSV or Parquet with a JSON sidecar); exit 1 on errors."""
    from dadyn.data.io import TABLE_SUFFIXES, read_recording
    from dadyn.data.validate import RecordingError

    files: list[Path] = []
    for p in paths:
        if p.is_dir():
            found = sorted(
                f
                for f in p.iterdir()
                if f.suffix.lower() in TABLE_SUFFIXES and not f.name.startswith(".")
            )
            if not found:
                raise fail(f"{p}: folder holds no .csv or .parquet recording")
            files += found
        elif p.exists():
            files.append(p)
        else:
            raise fail(f"{p}: no such file or folder")
    descriptors: dict[str, RobotDescriptor | None] = {}
    bad = 0
    for f in files:
        try:
            name = robot or read_recording(f, validate=False).meta.robot
            if name not in descriptors:
                try:
                    descriptors[name] = load_descriptor(name)
                except PluginError as exc:
                    if robot:
                        raise fail(str(exc)) from None
                    descriptors[name] = None
                    typer.echo(
                        f"note: robot {name!r} is not installed; fin count and sample rate "
                        "are not checked against a descriptor",
                        err=True,
                    )
            rec = read_recording(f, descriptor=descriptors[name])
        except RecordingError as exc:
            bad += 1
            typer.echo(f"FAIL {exc}", err=True)
        else:
            console.print(
                f"[green]ok[/]   {f} ({len(rec.table)} rows, {rec.duration:.1f} s, robot {name})",
                soft_wrap=True,
            )
    if bad:
        raise fail(f"{bad} of {len(files)} recording(s) failed validation")


@app.command("simulate")
def simulate(
    robot: Annotated[str, typer.Argument(help="A simulated robot plugin (ucat, microcat).")],
    out: Annotated[Path, typer.Option(help="Folder for the canonical recordings.")],
    minutes: Annotated[float, typer.Option(help="Minutes of training data.")] = 20.0,
    seed: Annotated[int, typer.Option(help="Dataset seed.")] = 0,
    workers: Annotated[int, typer.Option(help="Parallel simulation processes.")] = 2,
    force: Annotated[bool, typer.Option(help="Overwrite existing recordings.")] = False,
) -> None:
    """Simulate a robot's dataset: training, validation and three test recordings."""
    import time

    from dadyn.sim.dataset import simulate_dataset
    from dadyn.sim.robot import SimulatedRobot

    if minutes <= 0:
        raise fail(f"--minutes must be positive, got {minutes:g}")
    try:
        plugin = registry("robots").create(robot)
    except PluginError as exc:
        raise fail(str(exc)) from None
    if not isinstance(plugin, SimulatedRobot):
        raise fail(f"robot {robot!r} is not simulated: it has no hydrodynamic parameters")
    started = time.perf_counter()
    try:
        paths = simulate_dataset(
            plugin.descriptor(),
            plugin.hydrodynamics(),
            minutes=minutes,
            seed=seed,
            out_dir=out,
            force=force,
            workers=workers,
        )
    except FileExistsError as exc:
        raise fail(str(exc)) from None
    table = Table(title=f"{robot}: {len(paths)} recordings in {out}")
    for col in ("recording", "split", "rows", "minutes"):
        table.add_column(col)
    from dadyn.data.io import read_recording

    for path in paths:
        rec = read_recording(path, validate=False)
        table.add_row(
            rec.recording_id, str(rec.meta.split), str(len(rec.table)), f"{rec.duration / 60:.1f}"
        )
    console.print(table)
    console.print(f"simulated in {time.perf_counter() - started:.1f} s")


@app.command("run")
def run(
    source: Annotated[str | None, typer.Option(help="Source robot (default ucat).")] = None,
    target: Annotated[str | None, typer.Option(help="Target robot (default microcat).")] = None,
    aligner: Annotated[str | None, typer.Option(help="Aligner plugin (default mmd).")] = None,
    encoder: Annotated[str | None, typer.Option(help="Encoder plugin (default cnn).")] = None,
    probe: Annotated[str | None, typer.Option(help="Probe plugin (default linear).")] = None,
    epochs: Annotated[int | None, typer.Option(help="Training epochs (default 50).")] = None,
    seed: Annotated[int | None, typer.Option(help="Seed of the run (default 0).")] = None,
    out: Annotated[Path | None, typer.Option(help="Run folder (default runs/<names>).")] = None,
    config: Annotated[
        Path | None, typer.Option("--config", help="Experiment config (TOML, JSON or YAML).")
    ] = None,
    override: Annotated[
        list[str] | None,
        typer.Option("-o", "--override", help="key=value, e.g. -o train.lambda_dyn=0"),
    ] = None,
    cache_dir: Annotated[
        Path | None, typer.Option(help="Simulated-data cache (default ~/.cache/dadyn).")
    ] = None,
    force: Annotated[bool, typer.Option(help="Overwrite results in the run folder.")] = False,
    quiet: Annotated[bool, typer.Option(help="No progress bars.")] = False,
) -> None:
    """Train the paper's five models and score them on the target's test recordings."""
    import time

    from dadyn.cli_progress import RichReporter
    from dadyn.config_file import (
        ConfigFileError,
        apply_overrides,
        build_model,
        deep_merge,
        read_config_file,
    )
    from dadyn.experiment import ExperimentConfig, resolve_config, run_experiment
    from dadyn.report.run_folder import write_run
    from dadyn.report.tables import rich_table
    from dadyn.train import TrainingDivergedError

    try:
        data = deep_merge(
            ExperimentConfig().model_dump(mode="json"), read_config_file(config) if config else {}
        )
        flags = {
            "source.name": source,
            "target.name": target,
            "aligner.name": aligner,
            "encoder.name": encoder,
            "probe.name": probe,
            "train.epochs": epochs,
            "seed": seed,
        }
        data = apply_overrides(data, [f"{k}={v}" for k, v in flags.items() if v is not None])
        data = apply_overrides(data, list(override or []))
        cfg = resolve_config(build_model(ExperimentConfig, data, "invalid experiment config"))
    except (ConfigFileError, PluginError) as exc:
        raise fail(str(exc)) from None
    from dadyn.folder_robot import resolve_robot, robot_label

    try:
        src_label = robot_label(cfg.source.name, resolve_robot(cfg.source.name, cfg.source.params))
        tgt_label = robot_label(cfg.target.name, resolve_robot(cfg.target.name, cfg.target.params))
    except (PluginError, ValueError) as exc:
        raise fail(str(exc)) from None
    run_dir = out or Path("runs") / (
        f"{src_label}-to-{tgt_label}-{cfg.aligner.name}-{cfg.encoder.name}-seed{cfg.seed}"
    )
    from dadyn.report.run_folder import RESULT_FILES

    taken = [run_dir / f for f in RESULT_FILES if (run_dir / f).exists()]
    if taken and not force:
        raise fail(f"{run_dir} already holds results; pass --force to overwrite")
    started = time.perf_counter()
    try:
        with RichReporter(console, quiet=quiet) as reporter:
            results = run_experiment(cfg, cache_dir=cache_dir, reporter=reporter)
    except (TrainingDivergedError, PluginError, ValueError) as exc:
        raise fail(str(exc)) from None
    wall = time.perf_counter() - started
    write_run(results, run_dir, force=force, wall_time=wall)
    console.print(
        rich_table(
            results.table,
            title=f"{src_label} → {tgt_label} ({cfg.aligner.name}), target test recordings",
        )
    )
    console.print(f"results in {run_dir}/ ({wall:.0f} s)", soft_wrap=True)


from dadyn.cli_report import report  # noqa: E402

app.command("report")(report)


from dadyn.cli_compare import compare  # noqa: E402

app.command("compare")(compare)


from dadyn.cli_import import import_app  # noqa: E402

app.add_typer(import_app, name="import")


def main() -> None:
    """Entry point of the ``dadyn`` console script."""
    app()
