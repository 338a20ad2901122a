"""Rebound and rest of one grain dropped on a crystal of grains, in the CA and in the DEM.

The measure that fixes the CA's collision parameters (``dynamics.restitution`` and
``dynamics.friction``, docs/model.md) against the disc model: it is neither a segregation time
nor any other figure of the paper, but the rebound and rest behaviour, per-tap mechanics
that the DEM is the reference for. A small grain falls ``h`` rows onto three close-packed rows
of small grains, and comes to rest; both models report

- *first rebound*: the height of the first bounce above where the grain comes to rest, over
  the height it fell (release to rest);
- *climbed*: the rises of all its bounces after the first impact (each above
  ``BOUNCE_MIN`` rows, so that a resting disc's jitter is no bounce), summed, over the same
  fall: how long it takes to come to rest.

The CA runs :class:`~seg_env.engine.reference.ReferenceLattice` (the kernels' tested
reference, one sub-step at a time, which the kernel's cycle does not expose). The DEM drops a
disc at evenly spaced points across one disc spacing, since its rebound depends on where it
hits the disc below.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from seg_env.scenario import FALL_MODES, Dynamics, Scenario, load_scenario

#: The CA's drops per height: at least this many test seeds (the friction branch is a coin).
REBOUND_SEEDS = 32
#: Fall heights, rows: the lifts of a tap (2, 4) and a longer one.
DROP_HEIGHTS = (2, 4, 8)
#: The crystal: this many full rows of small grains in a container this many cells wide.
CRYSTAL_ROWS = 3
CRYSTAL_WIDTH = 12
#: Sub-steps (CA) or seconds (DEM) after which a drop is read, at rest or not.
CA_SUBSTEP_CAP = 500
DEM_SECONDS = 1.0
#: Longer falls, rows, for ``dynamics.max_speed`` (the cap on the speed a fall gains): where a
#: cap of 8 rows (the first release's capped fall) would bind. A tap's lifts are at most the
#: headroom (10 rows); a pour's grains fall up to the container's height. On a wider crystal,
#: so that a rebound of 12 rows does not reach a wall, and read after ``LONG_DEM_SECONDS``.
LONG_DROP_HEIGHTS = (8, 16, 24)
LONG_CRYSTAL_WIDTH = 48
LONG_DEM_SECONDS = 2.0
#: The capped fall: the first release's cap on a fall's speed, in rows.
CAPPED_MAX_SPEED = 8
#: The CA's collision parameters tried against the DEM: the first release's defaults (0.5,
#: 0.2) halved and doubled, and the steps between.
RESTITUTIONS = (0.25, 0.5, 0.75, 1.0)
FRICTIONS = (0.0, 0.1, 0.2, 0.4)
#: The top of glass beads' measured normal restitution (the DEM's default is the bottom):
#: docs/dem.md.
GLASS_HIGH = 0.97


@dataclass(frozen=True)
class Drop:
    """One drop: the first rebound and the climb after the first impact, each over the fall
    (release to rest), and the fall in rows; all NaN for a grain that never came to rest."""

    first_rebound: float
    climbed: float
    fall: float


NEVER_AT_REST = Drop(math.nan, math.nan, math.nan)
#: A step up by less than this (in the heights' unit) is rounding, not a bounce.
RISE_TOLERANCE = 1e-6
#: A bounce counts in the climb when it rises more than this many rows.
BOUNCE_MIN = 0.05


def measure(heights: np.ndarray) -> Drop:
    """:class:`Drop` from the grain's height (any unit) at each step, release first, rest
    last."""
    z = np.asarray(heights, np.float64)
    rest = z[-1]
    fall = z[0] - rest
    if fall <= 0:
        raise ValueError(f"heights: got a release {z[0]} not above the rest {rest}")
    # the first impact: the first step up once the grain has fallen half way (before that a
    # step up is the solver's settling of the release, not a bounce)
    up = (np.diff(z) > RISE_TOLERANCE) & (z[:-1] < z[0] - 0.5 * fall)
    if not up.any():
        return Drop(0.0, 0.0, float(fall))
    impact = int(np.argmax(up))
    after = z[impact:]
    # the rises of the bounces: each run of steps up, counted when it rises more than
    # BOUNCE_MIN (so that a resting disc's jitter is not a bounce)
    climb = 0.0
    low = after[0]
    for a, b in zip(after[:-1], after[1:], strict=True):
        if b < a:  # falling: a run up ended at a
            if a - low > BOUNCE_MIN:
                climb += a - low
            low = b
    if after[-1] - low > BOUNCE_MIN:
        climb += after[-1] - low
    return Drop(float((after.max() - rest) / fall), float(climb / fall), float(fall))


def crystal_scenario(column: int, width: int = CRYSTAL_WIDTH, **dynamics: float | str) -> Scenario:
    """``CRYSTAL_ROWS`` full rows of small grains, ``width`` cells wide, and one more grain
    resting on them in ``column`` (inner), no lift."""
    grains = [[row, c] for row in range(CRYSTAL_ROWS) for c in range(width)]
    data = {
        "name": "drop_on_crystal",
        "container": {
            "width": width,
            "height": 30,
            "headroom": 4,
            "profile": {"shape": "uniform", "amplitude": 0},
        },  # fmt: skip
        "particles": [
            {
                "species": "small",
                "count": len(grains) + 1,
                "positions": [*grains, [CRYSTAL_ROWS, column]],
            }
        ],  # fmt: skip
        "initial": {"method": "explicit"},
        "cycles": 0,
        "dynamics": dynamics,
    }
    return load_scenario(data)


def ca_drop(h: int, seed: int, width: int = CRYSTAL_WIDTH, **dynamics: float | str) -> Drop:
    """The CA: the top grain, on a crystal ``width`` cells wide in one of its 8 middle
    columns (by the seed), raised ``h`` rows (even: a translation) above its resting place
    and let go, sub-step by sub-step until nothing moves (at most ``CA_SUBSTEP_CAP``)."""
    from seg_env.codes import REST
    from seg_env.engine import Simulation
    from seg_env.engine.reference import ReferenceLattice
    from seg_env.engine.state import species_r2

    if h <= 0 or h % 2:
        raise ValueError(f"h: got {h}, expected an even number of rows > 0")
    scenario = crystal_scenario(width // 2 - 4 + seed % 8, width, **dynamics)
    d = scenario.dynamics
    sim = Simulation(scenario, seed=seed)
    ref = ReferenceLattice(sim.state, species_r2(scenario), d.restitution, d.friction,
                           d.max_speed, d.angle_of_repose)  # fmt: skip
    p = len(ref.centre) - 1
    row, col = ref.centre[p]
    for cell in ref.cells_at(p, (row, col)):
        del ref.occupant[cell]
    ref.centre[p] = (row + h, col)
    for cell in ref.cells_at(p, ref.centre[p]):
        ref.occupant[cell] = p
    ref.vdir[p], ref.speed[p] = REST, 0
    z = [row + h]
    for _ in range(CA_SUBSTEP_CAP):
        n_active, _ = ref.step(d.fall)
        z.append(ref.centre[p][0])
        if n_active == 0:
            return measure(np.array(z))
    return NEVER_AT_REST  # restitution 1 without friction: it bounces for ever


def dem_drop(h: int, where: float, restitution: float | None = None,
             width: int = CRYSTAL_WIDTH, seconds: float = DEM_SECONDS) -> Drop:  # fmt: skip
    """The DEM: a disc released ``h`` rows (``lift_mm``) above a resting place on
    ``CRYSTAL_ROWS`` close-packed rows of discs (no size spread) that span a container
    ``width`` cells wide, at ``where`` (0..1) of a disc spacing from the middle disc of the top
    row; its centre's height every step for ``seconds``. ``restitution``: the discs'
    (default: ``DemParams``')."""
    from seg_env.lab.dem import DemParams, DemSimulation
    from seg_env.lab.dem.params import D_LATTICE, ROW_MM, lift_mm

    params = DemParams(
        size_spread=0.0, **({} if restitution is None else {"restitution": restitution})
    )
    width_mm = width / D_LATTICE
    wide = int(width_mm)  # discs of the even rows, touching; the odd rows sit in their hollows
    x: list[float] = []
    y: list[float] = []
    for k in range(CRYSTAL_ROWS):
        n = wide if k % 2 == 0 else wide - 1
        x += [0.5 + i + 0.5 * (k % 2) for i in range(n)]
        y += [0.5 + k * math.sqrt(3.0) / 2.0] * n
    scenario = {"name": "drop_on_crystal",
                "container": {"width": width, "height": 30, "headroom": 10,
                              "profile": {"shape": "uniform", "amplitude": 0}},
                "particles": [{"species": "small", "count": len(x) + 1}],
                "initial": {"method": "layered"}, "cycles": 0}  # fmt: skip
    sim = DemSimulation(scenario, seed=0, params=params)
    top = max(y) + math.sqrt(3.0) / 2.0  # a hollow of the top row
    x0 = 0.5 + wide // 2 + where
    y0 = top + lift_mm(h)
    sim.set_positions(np.array([*x, x0]), np.array([*y, y0]))
    body = sim.bodies[-1]
    z = [body.position.y]
    for _ in range(round(seconds / sim.params.dt)):
        sim._step(1)
        z.append(body.position.y)
    return measure(np.array(z) / ROW_MM)


def _mean(drops: list[Drop]) -> tuple[float, float]:
    return (float(np.mean([d.first_rebound for d in drops])),
            float(np.mean([d.climbed for d in drops])))  # fmt: skip


def ca_means(h: int, seeds: range, width: int = CRYSTAL_WIDTH,
             **dynamics: float | str) -> tuple[float, float]:  # fmt: skip
    """Mean first rebound and climb of the CA's drops of ``h`` rows over ``seeds``."""
    return _mean([ca_drop(h, s, width, **dynamics) for s in seeds])


def dem_means(h: int, points: int, restitution: float | None = None,
              width: int = CRYSTAL_WIDTH,
              seconds: float = DEM_SECONDS) -> tuple[float, float]:  # fmt: skip
    """Mean first rebound and climb of the DEM's drops of ``h`` rows at ``points`` places."""
    return _mean([dem_drop(h, (i + 0.5) / points, restitution, width, seconds)
                  for i in range(points)])  # fmt: skip


def long_falls_markdown(seeds: range, points: int) -> str:
    """The long falls' table of the Rebound section: the first rebound of the DEM (its default
    restitution) and of the capped fall's CA (``CAPPED_MAX_SPEED``) and of the default, for
    ``LONG_DROP_HEIGHTS`` on a crystal ``LONG_CRYSTAL_WIDTH`` cells wide."""
    from seg_env.lab.dem import DemParams

    cap = Dynamics.max_speed
    rows = [(h, dem_means(h, points, None, LONG_CRYSTAL_WIDTH, LONG_DEM_SECONDS)[0],
             ca_means(h, seeds, LONG_CRYSTAL_WIDTH, max_speed=CAPPED_MAX_SPEED)[0],
             ca_means(h, seeds, LONG_CRYSTAL_WIDTH)[0]) for h in LONG_DROP_HEIGHTS]  # fmt: skip
    lines = ["Longer falls, for `max_speed` (the cap on the speed a fall gains, in rows of "
             "fall; docs/model.md, Knobs): the first rebound over the fall on a crystal "
             f"{LONG_CRYSTAL_WIDTH} cells wide (so that no rebound reaches a wall), the DEM at "
             f"restitution {DemParams.restitution:g} read after {LONG_DEM_SECONDS:g} s, the "
             f"CA capped at {CAPPED_MAX_SPEED} rows (the capped fall) and at the default, "
             f"{cap}.", "",
             f"| h | DEM {DemParams.restitution:g} first | CA first, `max_speed` "
             f"{CAPPED_MAX_SPEED} | CA first, `max_speed` {cap} |",
             "| ---: | ---: | ---: | ---: |"]  # fmt: skip
    lines += [f"| {h} | {dem:.2f} | {low:.2f} | {high:.2f} |" for h, dem, low, high in rows]
    return "\n".join(lines + [""])


def misfit(ca: dict[int, tuple[float, float]], dem: dict[int, tuple[float, float]]) -> float:
    """Root mean square difference of both measures over the drop heights (NaN where the CA's
    grain never comes to rest)."""
    d = [c - e for h in DROP_HEIGHTS for c, e in zip(ca[h], dem[h], strict=True)]
    return float(np.sqrt(np.mean(np.square(d))))


def rebound_section(seeds: range, points: int = 32) -> str:
    """The Rebound section of docs/crosscheck.md: the DEM's drops (its default restitution and
    ``GLASS_HIGH``) beside the CA's at its defaults, the misfit of the CA's collision
    parameters (``RESTITUTIONS`` x ``FRICTIONS``) against each, and the CA under each fall."""
    from seg_env.lab.dem import DemParams

    glass = (DemParams.restitution, GLASS_HIGH)
    dem = {e: {h: dem_means(h, points, e) for h in DROP_HEIGHTS} for e in glass}
    default = Dynamics()
    grid = {(r, f): {h: ca_means(h, seeds, restitution=r, friction=f) for h in DROP_HEIGHTS}
            for r in RESTITUTIONS for f in FRICTIONS}  # fmt: skip
    ca = grid[default.restitution, default.friction]

    def fit(e: float, key: tuple[float, float]) -> float:
        return float(np.nan_to_num(misfit(grid[key], dem[e]), nan=np.inf))

    best = {e: min(grid, key=lambda k, e=e: fit(e, k)) for e in glass}
    lines = ["## Rebound and rest of a dropped grain", "",
             f"One small grain falls h rows onto {CRYSTAL_ROWS} close-packed rows of small "
             f"grains that span the container ({CRYSTAL_WIDTH} cells) and comes to rest "
             "(`seg_env.lab.rebound`). *First*: its first bounce's height above where it comes to "
             "rest, over the height it fell; *climbed*: the rises of all its bounces after the "
             "first impact, summed, over the same fall (how long it takes to come to rest). The "
             f"DEM: discs of restitution {glass[0]:g} (its default: glass, docs/dem.md) and "
             f"{glass[1]:g} (the top of glass's measured range), no size spread, dropped at "
             f"{points} points across one disc spacing; the CA: seeds {seeds.start}.."
             f"{seeds.stop - 1}, the grain's column varied with the seed. A measure of rebound "
             "and rest, not of segregation, for the CA's `restitution` and `friction` "
             "(docs/model.md, Knobs).", "",
             "| h | " + " | ".join(f"DEM {e:g} first | DEM {e:g} climbed" for e in glass)
             + " | CA first | CA climbed |",
             "| ---: |" + " ---: |" * (2 * len(glass) + 2)]  # fmt: skip
    for h in DROP_HEIGHTS:
        lines.append(f"| {h} | " + " | ".join(f"{dem[e][h][0]:.2f} | {dem[e][h][1]:.2f}"
                                             for e in glass)
                     + f" | {ca[h][0]:.2f} | {ca[h][1]:.2f} |")  # fmt: skip
    lines += ["", "The CA's `restitution` and `friction` (defaults "
              f"{default.restitution:g} and {default.friction:g}, each halved and doubled, "
              "and the steps between): root mean square difference from the DEM at "
              f"restitution {glass[0]:g} / {glass[1]:g}, over both measures and every h; "
              "\u2014 where the CA's grain never comes to rest.", "",
              "| restitution | " + " | ".join(f"friction {f:g}" for f in FRICTIONS) + " |",
              "| ---: |" + " ---: |" * len(FRICTIONS)]  # fmt: skip

    def cell(key: tuple[float, float]) -> str:
        if not np.isfinite(fit(glass[0], key)):
            return "\u2014"
        return " / ".join((f"**{fit(e, key):.2f}**" if best[e] == key else f"{fit(e, key):.2f}")
                          for e in glass)  # fmt: skip

    for r in RESTITUTIONS:
        lines.append(f"| {r:g} | " + " | ".join(cell((r, f)) for f in FRICTIONS) + " |")
    lines += [
        "",
        "Nearest each DEM (bold): "
        + "; ".join(
            f"restitution {best[e][0]:g} with friction {best[e][1]:g} at {e:g}" for e in glass
        )
        + ". The defaults' misfit: "
        + " and ".join(f"{fit(e, (default.restitution, default.friction)):.2f}" for e in glass)
        + ".",
        "",
    ]
    # the default fall's drops are the grid's default pair
    falls = {fall: ca if fall == default.fall
             else {h: ca_means(h, seeds, fall=fall) for h in DROP_HEIGHTS}
             for fall in FALL_MODES}  # fmt: skip
    lines += ["The CA's drops under each value of `dynamics.fall` (its defaults otherwise): "
              "first / climbed at h = " + ", ".join(map(str, DROP_HEIGHTS)) + ".", "",
              "| fall | " + " | ".join(f"h = {h}" for h in DROP_HEIGHTS) + " |",
              "| --- |" + " ---: |" * len(DROP_HEIGHTS)]  # fmt: skip
    for fall, got in falls.items():
        lines.append(f"| `{fall}` | " + " | ".join(f"{got[h][0]:.2f} / {got[h][1]:.2f}"
                                                 for h in DROP_HEIGHTS) + " |")  # fmt: skip
    return "\n".join([*lines, "", long_falls_markdown(seeds, points)])
