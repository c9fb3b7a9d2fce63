"""``dadyn robots show REF [-o key=value] [--vs REF]``: a robot's descriptor, a plugin's or a
data folder's, with the robot's parameters (``-o scale=0.5``: a scaled copy)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated

import typer
from rich.markup import escape

from dadyn.cli.console import console

if TYPE_CHECKING:
    from rich.table import Table

    from dadyn.robot import RobotDescriptor

robots_app = typer.Typer(help="Inspect robot descriptors.", no_args_is_help=True)

ROBOT_REF_HELP = "A robot plugin name (ucat) or a robot folder with robot.toml (./labs/bigbot)."
ROBOT_OVERRIDE_HELP = "A robot parameter as key=value, e.g. -o scale=0.5 (dadyn plugins show ucat)."


def _fmt_vec(v: tuple[float, ...]) -> str:
    return "(" + ", ".join(f"{c:.3g}" for c in v) + ")"


def _fmt_range(r: tuple[float, float]) -> str:
    return f"[{r[0]:.3g}, {r[1]:.3g}]"


def _body_table(d: RobotDescriptor) -> Table:
    from rich.table import Table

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
    return body


def _fin_tables(d: RobotDescriptor) -> tuple[Table, Table]:
    """The fins' geometry, and their command ranges."""
    from rich.table import Table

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
    return geometry, commands


def _sensor_table(d: RobotDescriptor) -> Table:
    from rich.table import Table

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
    return sensors


def _ratio_table(d: RobotDescriptor, other: RobotDescriptor) -> Table:
    from rich.table import Table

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
    return table


@robots_app.command("show")
def robots_show(
    ref: Annotated[str, typer.Argument(metavar="ROBOT", help=ROBOT_REF_HELP)],
    vs: Annotated[
        str | None,
        typer.Option("--vs", help="Show scale ratios against this robot (a name or a folder)."),
    ] = None,
    override: Annotated[
        list[str] | None, typer.Option("-o", "--override", help=ROBOT_OVERRIDE_HELP)
    ] = None,
) -> None:
    """Show a robot's descriptor, and its scale ratios against another robot."""
    from dadyn.config_file import apply_overrides
    from dadyn.folder_robot import resolve_robot

    d = resolve_robot(ref, apply_overrides({}, list(override or []))).descriptor()
    other = resolve_robot(vs).descriptor() if vs else None
    console.print(_body_table(d))
    for table in _fin_tables(d):
        console.print(table)
    console.print(_sensor_table(d))
    if other is not None:
        console.print(_ratio_table(d, other))
