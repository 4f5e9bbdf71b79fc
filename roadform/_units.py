"""Units at the edges: SI inside, unit-suffixed names (``*_mm``, ``*_deg``) outside.

A configuration field holds an SI value; its external name is the field
name plus the suffix of its edge unit (``crown_radius`` -> ``crown_radius_mm``).
"""

from __future__ import annotations

import math

#: edge unit -> (multiplier, divisor, SI unit name); SI = value * multiplier / divisor.
#: Exact divisors keep ``416 mm`` equal to the literal ``0.416``.
UNITS: dict[str, tuple[float, float, str]] = {
    "m": (1.0, 1.0, "m"),
    "mm": (1.0, 1000.0, "m"),
    "deg": (math.pi, 180.0, "rad"),
    "kg": (1.0, 1.0, "kg"),
    "MPa": (1e6, 1.0, "Pa"),
    "m2": (1.0, 1.0, "m^2"),
    "m3": (1.0, 1.0, "m^3"),
    "N_s_per_m": (1.0, 1.0, "N s/m"),
    "rpm": (math.pi, 30.0, "rad/s"),
    "m_per_min": (1.0, 60.0, "m/s"),
    "MJ_per_m3": (1e6, 1.0, "J/m^3"),
    "1": (1.0, 1.0, "1"),  # dimensionless: the key carries no suffix
}


def to_si(value: float, unit: str) -> float:
    """Convert `value` given in the edge `unit` to SI."""
    mult, div, _ = UNITS[unit]
    return value * mult / div


def from_si(value: float, unit: str) -> float:
    """Convert an SI `value` to the edge `unit`."""
    mult, div, _ = UNITS[unit]
    return value * div / mult


def si_name(unit: str) -> str:
    """Name of the SI unit that `unit` converts to."""
    return UNITS[unit][2]
