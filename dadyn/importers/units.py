"""Units a mapping may declare, their factors to SI, and the depth → pressure conversion.

A mapped value becomes SI as ``(raw · scale + offset) · factor(unit)``, then, for
``convert = "depth_to_pressure"``, ``p = p_atm + ρ g · depth``.
"""

from __future__ import annotations

import math

import numpy as np

from dadyn.data.schema import column_unit
from dadyn.robot import G0

__all__ = [
    "DIMENSIONS",
    "TIME_UNITS",
    "depth_to_pressure",
    "dimension_of",
    "unit_factor",
]

_DEG = math.pi / 180.0

DIMENSIONS: dict[str, tuple[str, dict[str, float]]] = {
    "rad": ("an angle", {"rad": 1.0, "deg": _DEG, "mrad": 1e-3}),
    "rad/s": ("an angular rate", {"rad/s": 1.0, "deg/s": _DEG, "mrad/s": 1e-3}),
    "m/s²": (
        "an acceleration",
        {"m/s²": 1.0, "m/s^2": 1.0, "m/s2": 1.0, "g": G0, "mg": 1e-3 * G0},
    ),
    "Pa": (
        "a pressure",
        {"Pa": 1.0, "hPa": 100.0, "kPa": 1e3, "mbar": 100.0, "bar": 1e5, "psi": 6894.757293168},
    ),
    "m": ("a length", {"m": 1.0, "cm": 1e-2, "mm": 1e-3}),
    "m/s": ("a velocity", {"m/s": 1.0, "cm/s": 1e-2, "mm/s": 1e-3}),
    "Hz": ("a frequency", {"Hz": 1.0}),
    "s": ("a time", {"s": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6, "ns": 1e-9}),
}
"""SI unit → (what it measures, {accepted unit: factor to the SI unit})."""

TIME_UNITS: tuple[str, ...] = tuple(DIMENSIONS["s"][1])


def dimension_of(column: str, convert: str | None = None) -> str:
    """The SI unit a mapped source value is measured in before conversion.

    ``pressure`` converted from depth is a length; every other column is in its canonical unit.
    """
    if convert == "depth_to_pressure":
        return "m"
    return column_unit(column)


def unit_factor(si: str, unit: str | None) -> float:
    """Factor from ``unit`` to the SI unit ``si`` (1 for ``None``).

    Raises
    ------
    ValueError
        ``unit`` does not measure what ``si`` measures; the message lists the accepted units.
    """
    if unit is None:
        return 1.0
    what, units = DIMENSIONS[si]
    if unit not in units:
        raise ValueError(f"{unit!r} is not {what} unit; use one of: {', '.join(units)}")
    return units[unit]


def depth_to_pressure(
    depth: np.ndarray, *, water_density: float, atmospheric_pressure: float, g: float = G0
) -> np.ndarray:
    """Absolute pressure [Pa] at ``depth`` [m, positive down]: ``p_atm + ρ g depth``."""
    return atmospheric_pressure + water_density * g * depth
