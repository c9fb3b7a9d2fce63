"""The four-fin layout shared by the CAT family of robots (U-CAT, Micro-CAT and kin).

Two *lateral* fins sit forward on the hull's sides; their shafts point outwards (tilted down
by ``shaft_tilt``) so that sweeping the offset φc turns their mean thrust through the whole
x–z plane (forward, up, back, down). Two *vertical* fins sit aft on the top and bottom;
their shafts are vertical and their offset stays near zero, so they push forward and, through
the blade's side force, shake the body in sway and roll at the fin frequency. The layout is an
engineering estimate [E] of the paper's description ("four independently controlled fins";
lateral fins over [−π, π], vertical fins within ±0.05 rad) and the 30° shaft tilt seen in
public U-CAT code [C].

``shaft_axis`` is the axis of *positive* rotation. The right fin's axis is the left fin's
mirrored as a pseudo-vector (the same physical shaft line, opposite sense), so equal commands on
the two lateral fins give mirror-image thrust and no yaw; both vertical fins turn about +z.
"""

from __future__ import annotations

import math
from typing import Any

from dadyn.robot import FinSpec, RobotDescriptor


def cat_fin_layout(
    *,
    length: float,
    diameter: float,
    fin_area: float,
    fin_length: float,
    amplitude_max: float,
    frequency_range: tuple[float, float],
    shaft_tilt: float = math.radians(30.0),
    vertical_offset_max: float = 0.05,
) -> tuple[FinSpec, ...]:
    """Four fins scaled to a hull of ``length`` × ``diameter`` (body frame x fwd, y left, z up).

    Parameters
    ----------
    length, diameter
        Hull length and diameter [m]; fin roots sit at ±0.3·length and on the hull surface.
    fin_area, fin_length
        Blade area [m²] and span [m] of each fin.
    amplitude_max
        Largest oscillation amplitude [rad].
    frequency_range
        Oscillation frequencies the robot runs at [Hz].
    shaft_tilt
        Downward tilt of the lateral fins' shafts from the horizontal [rad].
    vertical_offset_max
        Largest offset of the vertical fins [rad].
    """
    x_lat, x_vert = 0.3 * length, -0.3 * length
    r = diameter / 2.0
    c, s = math.cos(shaft_tilt), math.sin(shaft_tilt)
    common = {
        "area": fin_area,
        "length": fin_length,
        "amplitude_range": (0.0, amplitude_max),
        "frequency_range": frequency_range,
    }
    return (
        FinSpec(
            name="front_left",
            role="lateral",
            position=(x_lat, r, 0.0),
            shaft_axis=(0.0, c, -s),
            reference_direction=(1.0, 0.0, 0.0),
            offset_range=(-math.pi, math.pi),
            **common,
        ),
        FinSpec(
            name="front_right",
            role="lateral",
            position=(x_lat, -r, 0.0),
            shaft_axis=(0.0, c, s),
            reference_direction=(1.0, 0.0, 0.0),
            offset_range=(-math.pi, math.pi),
            **common,
        ),
        FinSpec(
            name="rear_top",
            role="vertical",
            position=(x_vert, 0.0, r),
            shaft_axis=(0.0, 0.0, 1.0),
            reference_direction=(1.0, 0.0, 0.0),
            offset_range=(-vertical_offset_max, vertical_offset_max),
            **common,
        ),
        FinSpec(
            name="rear_bottom",
            role="vertical",
            position=(x_vert, 0.0, -r),
            shaft_axis=(0.0, 0.0, 1.0),
            reference_direction=(1.0, 0.0, 0.0),
            offset_range=(-vertical_offset_max, vertical_offset_max),
            **common,
        ),
    )


def cat_descriptor(
    *,
    fin_area: float,
    fin_length: float,
    amplitude_max: float,
    frequency_range: tuple[float, float],
    **fields: Any,
) -> RobotDescriptor:
    """A CAT-family robot: ``RobotDescriptor(**fields)`` with the :func:`cat_fin_layout` fins.

    The fin roots are placed from the ``length`` and ``hull_diameter`` in ``fields``, the same
    figures the descriptor records, so the two cannot disagree.
    """
    missing = [k for k in ("length", "hull_diameter") if k not in fields]
    if missing:
        raise TypeError(f"cat_descriptor needs the hull's {' and '.join(missing)}")
    fins = cat_fin_layout(
        length=fields["length"],
        diameter=fields["hull_diameter"],
        fin_area=fin_area,
        fin_length=fin_length,
        amplitude_max=amplitude_max,
        frequency_range=frequency_range,
    )
    return RobotDescriptor(fins=fins, **fields)
