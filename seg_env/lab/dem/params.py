"""The DEM's physical scale, its parameters (:class:`DemParams`) and the records it returns.

Scale: the length unit d is the equal-area diameter of a small lattice cell, d = 1 mm, and
g = 9.81 m/s^2; lengths are in mm, times in s, so g = 9810 mm/s^2. Masses are disc areas in
mm^2 (a uniform areal density of 1); only ratios of masses and energies matter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, NamedTuple

import numpy as np

#: Lattice spacings per d: the equal-area diameter of a cell of area sqrt(3)/2 (about 1.0501).
D_LATTICE = 2.0 * math.sqrt(math.sqrt(3.0) / (2.0 * math.pi))
#: Height of one lattice row in mm (sqrt(3)/2 spacings, about 0.8247 mm).
ROW_MM = (math.sqrt(3.0) / 2.0) / D_LATTICE
#: Gravity, mm/s^2.
G_MM = 9810.0
#: Diameter of a small disc without spread, mm (d).
SMALL_DIAMETER = 1.0
#: Area fraction of the inner container and headroom that the discs may fill (a poured 2-D
#: bed packs at about 0.80-0.84): more disc area than this is "a container they do not fit in".
MAX_PACKING = 0.8

MODES = ("tap", "sine")
LIFTS = ("ramp", "rigid")


def lift_mm(h: float) -> float:
    """The container's travel for a lift of ``h`` lattice rows, mm (0.825 h)."""
    return float(h) * ROW_MM


def intruder_diameter(cells: int) -> float:
    """Equal-area diameter, mm, of a lattice disk of ``cells`` cells (sqrt(cells) d)."""
    return math.sqrt(cells) * SMALL_DIAMETER


def _fail(name: str, value: Any, expected: str) -> ValueError:
    return ValueError(f"dem.{name}: got {value!r}, expected {expected}")


def _number(name: str, value: Any, lo: float, hi: float = math.inf, open_lo: bool = False,
            open_hi: bool = False) -> None:  # fmt: skip
    ok = (
        not isinstance(value, bool)
        and isinstance(value, (int, float, np.integer, np.floating))
        and math.isfinite(float(value))
        and (lo < value if open_lo else lo <= value)
        and (value < hi if open_hi else value <= hi)
    )
    if not ok:
        if hi == math.inf:
            expected = f"a number {'>' if open_lo else '>='} {lo:g}"
        else:
            left, right = "(" if open_lo else "[", ")" if open_hi else "]"
            expected = f"a number in {left}{lo:g}, {hi:g}{right}"
        raise _fail(name, value, expected)


def _integer(name: str, value: Any, minimum: int) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise _fail(name, value, f"an integer >= {minimum}")


@dataclass(frozen=True)
class DemParams:
    """Parameters of the disc model (docs/dem.md gives each default's reason).

    Every field is checked in ``__post_init__``; a bad value is a ``ValueError`` that names
    the field (``dem.<field>``), the value and what was expected.
    """

    dt: float = 1e-3  # s; a falling disc moves < 0.25 d per step at h = 5
    iterations: int = 10  # pymunk solver iterations per step (its default)
    grain_friction: float = 0.5  # Coulomb friction disc-disc (glass beads 0.3-0.5)
    restitution: float = 0.9  # normal restitution, every contact (glass beads: 0.9-0.97)
    wall_friction: float = 0.5  # disc-side-wall friction; 0 is Fig 12, 0.5 Figs 14-15
    floor_friction: float = 0.5  # disc-floor friction
    collision_slop: float = 0.01  # mm of overlap pymunk leaves alone (1 % of d)
    size_spread: float = 0.05  # small diameters uniform in d * [1 - s, 1 + s]
    rest_speed: float = 1.0  # mm/s; at rest: mean kinetic energy per disc < m_d v^2 / 2
    check_every: int = 5  # steps between two rest checks
    hold_cap: float = 1.0  # s; the longest hold of a cycle
    lift: str = "ramp"  # "ramp": the container is driven up; "rigid": translated at once
    lift_speed: float = 100.0  # mm/s; top speed of the ramped lift
    lift_accel: float = 0.5  # g; acceleration of the ramped lift (< 1: the bed stays down)
    withdraw_accel: float = 2.0  # g; the container falls away at this (> 1: faster than g)
    mode: str = "tap"  # "tap" (lift, withdraw, hold) or "sine" (one period, no hold)
    gamma: float = 2.0  # sine mode: peak acceleration / g
    pour_drag: float = 50.0  # 1/s; linear drag while the bed is poured (terminal 196 mm/s)
    pour_cap: float = 5.0  # s; the longest pour (and again the longest settle after it)

    def __post_init__(self) -> None:
        _number("dt", self.dt, 0.0, 0.01, open_lo=True)
        _integer("iterations", self.iterations, 1)
        for name in ("grain_friction", "wall_friction", "floor_friction"):
            _number(name, getattr(self, name), 0.0)
        _number("restitution", self.restitution, 0.0, 1.0)
        _number("collision_slop", self.collision_slop, 0.0, 0.5)
        _number("size_spread", self.size_spread, 0.0, 0.3)
        _number("rest_speed", self.rest_speed, 0.0, open_lo=True)
        _integer("check_every", self.check_every, 1)
        _number("hold_cap", self.hold_cap, 0.0, open_lo=True)
        if self.lift not in LIFTS:
            raise _fail("lift", self.lift, f"one of {LIFTS}")
        _number("lift_speed", self.lift_speed, 0.0, open_lo=True)
        _number("lift_accel", self.lift_accel, 0.0, 1.0, open_lo=True, open_hi=True)
        _number("withdraw_accel", self.withdraw_accel, 1.0, open_lo=True)
        if self.mode not in MODES:
            raise _fail("mode", self.mode, f"one of {MODES}")
        _number("gamma", self.gamma, 0.0, open_lo=True)
        _number("pour_drag", self.pour_drag, 0.0)
        _number("pour_cap", self.pour_cap, 0.0, open_lo=True)

    def as_dict(self) -> dict[str, Any]:
        """The fields as a plain mapping (for reports)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class DemCycle:
    """What one DEM cycle (or the preparation of the bed) did."""

    cycle: int  # cycles completed, this one included (0 for the preparation)
    sim_time: float  # simulated seconds of the whole cycle
    hold_time: float  # simulated seconds from the container's stop to rest (or the cap)
    wall_time: float  # wall-clock seconds it took
    at_rest: bool  # the rest criterion was met before the cap
    steps: int  # pymunk steps


class DemPositions(NamedTuple):
    """Disc centres and sizes in particle-id order (the scenario's order of groups)."""

    x: np.ndarray  # (N,) float64, mm from the left wall's face
    y: np.ndarray  # (N,) float64, mm above the floor's face
    radius: np.ndarray  # (N,) float64, mm
    species: np.ndarray  # (N,) int32 species ids
