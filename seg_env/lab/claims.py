"""The paper's observations as claims on unseen seeds.

Each claim is a function that runs its experiment on the test seeds (:mod:`seg_env.lab.seeds`: no
parameter was chosen on them) and returns what it measured and whether the claim holds. They
are shared by ``seg-env reproduce claims`` (the Claims section of docs/reproduction.md) and
``tests/test_claims.py``, so a table and its test cannot disagree.

Statistics: a comparison of two sets of segregation times is scipy's one-sided log-rank test,
which counts the runs censored at the cycle cap (:func:`logrank_p`); a displacement is compared
with noise by its standard error over seeds.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from seg_env import metrics
from seg_env.backend import map_seeds
from seg_env.codes import SMALL
from seg_env.engine import Simulation
from seg_env.lab import measures
from seg_env.lab.controls import centre_and_wall
from seg_env.lab.pertap import LAG_CANDIDATE
from seg_env.lab.rebound import CAPPED_MAX_SPEED
from seg_env.lab.repose import with_shape
from seg_env.lab.runs import (
    COLLISION_SENSITIVITY,
    fig12_final_heights,
    fig12_heights,
    t_all_times,
)
from seg_env.lab.seeds import CALIBRATION_SEEDS, first_test_seeds
from seg_env.lab.stats import (
    censored_share,
    logrank_p,
    mean_se,
    median_value,
)
from seg_env.scenario import FALL_MODES, Dynamics, Scenario, load_scenario

#: Seeds per set of runs: a log-rank comparison needs at least 32.
CLAIM_SEEDS = 32
CYCLES = 200
#: Fig 13's three readings (less lift toward the walls, about h/3 there), at h = 3
#: (:func:`seg_env.lab.repose.with_shape`); the bundled default of fig14_medium, fig15_large and
#: mixing_medium is ``DEFAULT_SHAPE``.
SHAPES = ("linear", "parabolic", "wall_layer")
DEFAULT_SHAPE = "wall_layer"
SIGNIFICANCE = 0.05
#: Standard errors a displacement must clear to count as more than noise.
NOISE_SE = 2.5
AMPLITUDES = (1, 2, 3, 4, 5)
#: The centre lifts at which item 3 reports where the intruders end (the claim reads h = 3).
TOP_AMPLITUDES = (2, 3, 4, 5)


@dataclass(frozen=True)
class TappedRun:
    """One run of ``CYCLES`` cycles: T_all (None: censored), whether every intruder had been
    at the surface by the end, the centre's growth over the edges (rows), the mass-weighted
    vertical displacement of the middle third and of the wall bands (rows,
    :func:`seg_env.lab.controls.centre_and_wall`), the windowed roll and central upflow
    (:func:`seg_env.lab.measures.windowed_flow`: 10-cycle windows from cycle 50), the share of
    intruders visible from above and near the walls at the end, and the first and last beds'
    particle centres."""

    seed: int
    t_all: int | None
    every_one_up: bool
    growth: float
    centre_up: float
    wall_up: float
    windowed_roll: float  # measures.windowed_flow: the roll summed over 10-cycle windows
    central_upflow: float  # the middle third's small grains' rise, summed the same way
    flow: tuple  # flow_field of the same windows: (x, y, dx, dy) per bin of starting place
    visible: float
    near_walls: float
    first: dict
    last: dict


def tapped(scenario: Scenario, seed: int, cycles: int = CYCLES) -> TappedRun:
    """Tap ``scenario`` for ``cycles`` cycles from its start bed and measure it."""
    sim = Simulation(scenario, seed=seed)
    first = sim.snapshot()
    seen = np.zeros(metrics.intruder_ids(first).size, bool)
    t_all = None
    windows = []
    for k in range(1, cycles + 1):
        sim.run_cycle()
        if k >= measures.ROLL_FROM and (k - measures.ROLL_FROM) % measures.ROLL_WINDOW == 0:
            windows.append(sim.snapshot())
        top = metrics.intruders_at_surface(sim.snapshot())
        seen |= top
        if t_all is None and top.size and top.all():
            t_all = k
    last = sim.snapshot()
    centre, wall = centre_and_wall(first, last)
    roll, upflow = measures.windowed_flow(windows)
    return TappedRun(
        seed=seed,
        t_all=t_all,
        every_one_up=bool(seen.all()),
        growth=measures.centre_over_edges(last) - measures.centre_over_edges(first),
        centre_up=centre,
        wall_up=wall,
        windowed_roll=roll,
        central_upflow=upflow,
        flow=flow_field(windows),
        visible=float(np.mean(metrics.intruders_at_surface(last))) if seen.size else math.nan,
        near_walls=measures.near_walls(last),
        first=first,
        last=last,
    )


#: Bins of the flow picture: columns and rows of the container per arrow.
FLOW_BINS = (11, 6)


def flow_field(windows: list[dict], bins: tuple[int, int] = FLOW_BINS) -> tuple:
    """The small grains' flow: per bin of where they start each window (bins over the width
    and the first window's bed height), their mean displacement over that window (columns,
    rows), summed over the windows; ``(x, y, dx, dy)`` of the bin centres (NaN: a bin no
    small grain started in, in any window)."""
    n = bins[0] * bins[1]
    dx, dy, seen = np.zeros(n), np.zeros(n), np.zeros(n, bool)
    if len(windows) < 2:
        return np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan)
    width = windows[0]["species"].shape[1]
    small = np.asarray(windows[0]["particle_species"]) == SMALL
    height = max(float(np.asarray(windows[0]["particle_centre"])[small, 0].max()) + 1.0, 1.0)
    for before, after in zip(windows[:-1], windows[1:], strict=True):
        c0 = np.asarray(before["particle_centre"])[small]
        c1 = np.asarray(after["particle_centre"])[small]
        x0, x1 = measures.physical_x(c0), measures.physical_x(c1)
        bx = np.clip((x0 / width * bins[0]).astype(int), 0, bins[0] - 1)
        by = np.clip((c0[:, 0] / height * bins[1]).astype(int), 0, bins[1] - 1)
        k = bx * bins[1] + by
        count = np.bincount(k, minlength=n)
        has = count > 0
        sx = np.bincount(k, weights=x1 - x0, minlength=n)
        sy = np.bincount(k, weights=(c1[:, 0] - c0[:, 0]).astype(float), minlength=n)
        dx[has] += sx[has] / count[has]
        dy[has] += sy[has] / count[has]
        seen |= has
    i, j = np.divmod(np.arange(n), bins[1])
    xs, ys = (i + 0.5) * width / bins[0], (j + 0.5) * height / bins[1]
    return xs, ys, np.where(seen, dx, np.nan), np.where(seen, dy, np.nan)


def flow_arrows(runs: list[TappedRun], ax: Any, title: str) -> None:
    """The mean of the runs' :func:`flow_field`, as arrows in physical units."""
    x, y = runs[0].flow[0], runs[0].flow[1]
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # bins no grain started in
        dx = np.nanmean([r.flow[2] for r in runs], axis=0)
        dy = np.nanmean([r.flow[3] for r in runs], axis=0) * math.sqrt(3) / 2
    # half length: the sum over the windows is long beside the bins (the text gives the scale)
    ax.quiver(x, y * math.sqrt(3) / 2, dx, dy, angles="xy", scale_units="xy", scale=2)
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("x (cell widths)")


def runs_of(scenario: Scenario, seeds: range, cycles: int = CYCLES) -> list[TappedRun]:
    return map_seeds(partial(tapped, scenario, cycles=cycles), seeds)


@dataclass(frozen=True)
class ShapeSummary:
    """Item 1 (profile robustness) for one shape, with the convection of item 5."""

    shape: str
    every_one_up: float  # share of runs in which every intruder reached the surface
    growth: float  # median over seeds, rows
    centre_up: tuple[float, float]  # mean, se
    extra_up: tuple[float, float]  # centre_up minus the uniform lift's, paired over seeds
    walls_minus_centre: tuple[float, float]  # minus the uniform lift's, paired over seeds
    growth_over_uniform: float  # median growth minus the uniform lift's median, rows
    windowed_roll: tuple[float, float]  # the windowed roll minus the uniform lift's, paired
    central_upflow: tuple[float, float]  # the middle third's windowed rise (reported)
    median_t_all: float
    censored: float

    @property
    def convects(self) -> bool:
        """Up the middle, and down the walls relative to the centre, each beyond what the
        uniform lift gives on the same seeds (compaction) by more than ``NOISE_SE`` standard
        errors, over the whole run and as a flow (the windowed roll from cycle 50: a roll that
        lasts, not only the transients of the intruders' rise and the mound's settling)."""
        (up, up_se), (wall, wall_se) = self.extra_up, self.walls_minus_centre
        roll, roll_se = self.windowed_roll
        return up > NOISE_SE * up_se and wall < -NOISE_SE * wall_se and roll > NOISE_SE * roll_se

    @property
    def holds(self) -> bool:
        return (self.every_one_up == 1.0 and self.growth >= 1.0
                and self.growth_over_uniform >= 2.0 and self.convects
                and self.censored <= 0.1)  # fmt: skip


def summarise(shape: str, runs: list[TappedRun], flat: list[TappedRun]) -> ShapeSummary:
    times = [r.t_all for r in runs]
    return ShapeSummary(
        shape=shape,
        every_one_up=float(np.mean([r.every_one_up for r in runs])),
        growth=float(np.nanmedian([r.growth for r in runs])),
        centre_up=mean_se([r.centre_up for r in runs]),
        extra_up=mean_se([r.centre_up - f.centre_up for r, f in zip(runs, flat, strict=True)]),
        walls_minus_centre=mean_se(
            [
                (r.wall_up - r.centre_up) - (f.wall_up - f.centre_up)
                for r, f in zip(runs, flat, strict=True)
            ]
        ),  # fmt: skip
        growth_over_uniform=float(
            np.nanmedian([r.growth for r in runs]) - np.nanmedian([f.growth for f in flat])
        ),  # fmt: skip
        windowed_roll=mean_se(
            [r.windowed_roll - f.windowed_roll for r, f in zip(runs, flat, strict=True)]
        ),
        central_upflow=mean_se([r.central_upflow for r in runs]),
        median_t_all=median_value(times),
        censored=censored_share(times),
    )


@dataclass(frozen=True)
class Claims:
    """Every run the claims need, made once (``seg-env reproduce claims`` and the tests)."""

    seeds: range
    cycles: int
    shapes: dict[str, list[TappedRun]]  # fig14_medium under each shape and "uniform"
    fig15: list[TappedRun]  # fig15_large under its default profile
    fig15_shapes: dict[str, list[int | None]]  # fig15_large's T_all under each of SHAPES
    top_by_h: dict[tuple[str, int], tuple[float, float]]  # (visible, near walls) at cycles, h
    fig16: dict[tuple[str, int], list[int | None]]  # T_all at each centre lift h
    fig12: tuple[np.ndarray, np.ndarray]  # intruder heights / bed height at 0 and cycles


def run_claims(seeds: int = CLAIM_SEEDS, cycles: int = CYCLES, **dynamics: float | str) -> Claims:
    """Make every run: fig14_medium under each of ``SHAPES`` and a uniform lift (h = 3),
    fig15_large under its default profile, Fig 16's amplitudes and Fig 12; ``dynamics``
    overrides the scenarios' rule parameters (as ``fall="synchronous"``)."""
    chosen = first_test_seeds(seeds)

    def scenario(name: str) -> Scenario:
        return load_scenario(name).with_dynamics(**dynamics)

    fig14 = scenario("fig14_medium")
    shapes = {s: runs_of(with_shape(fig14, s), chosen, cycles) for s in (*SHAPES, "uniform")}
    fig15 = runs_of(scenario("fig15_large"), chosen, cycles)
    fig15_shapes = {s: [r.t_all for r in fig15] if s == DEFAULT_SHAPE else
                    t_all_times(with_shape(scenario("fig15_large"), s), chosen, cycles)
                    for s in SHAPES}  # fmt: skip
    fig16 = {(name, h): t_all_times(scenario(name).with_profile(amplitude=h), chosen, cycles)
             for name in ("fig14_medium", "fig15_large") for h in AMPLITUDES}  # fmt: skip
    z = [h for h, _ in map_seeds(partial(fig12_heights, checkpoints=(0, cycles), **dynamics),
                                 chosen)]  # fmt: skip
    fig12 = (np.concatenate([h[0] for h in z]), np.concatenate([h[cycles] for h in z]))
    top_by_h = {}
    for name, at_3 in (("fig14_medium", shapes[DEFAULT_SHAPE]), ("fig15_large", fig15)):
        for h in TOP_AMPLITUDES:
            runs = at_3 if h == 3 else runs_of(scenario(name).with_profile(amplitude=h), chosen,
                                                 cycles)  # fmt: skip
            top_by_h[name, h] = (float(np.mean([r.visible for r in runs])),
                                 float(np.mean([r.near_walls for r in runs])))  # fmt: skip
    return Claims(chosen, cycles, shapes, fig15, fig15_shapes, top_by_h, fig16, fig12)


# ---------------------------------------------------------------- the claims, one by one


def profile_robustness(c: Claims) -> tuple[list[ShapeSummary], float, bool]:
    """Item 1: each shape's summary, the ratio of the largest median T_all to the smallest,
    and whether the claim holds (every shape, and the ratio at most 2)."""
    rows = [summarise(s, c.shapes[s], c.shapes["uniform"]) for s in SHAPES]
    medians = [r.median_t_all for r in rows]
    ratio = max(medians) / min(medians) if min(medians) > 0 else math.inf
    return rows, ratio, all(r.holds for r in rows) and ratio <= 2.0


def fig14_time(c: Claims) -> tuple[float, float, bool]:
    """Item 2: Fig 14's median T_all and censored share (default profile); holds in 20..60
    with at most 10 % censored."""
    times = [r.t_all for r in c.shapes[DEFAULT_SHAPE]]
    m, cens = median_value(times), censored_share(times)
    return m, cens, 20 <= m <= 60 and cens <= 0.1


def fig15_sooner(c: Claims) -> tuple[float, bool]:
    """Item 2: Fig 15 sooner than Fig 14 (log-rank p)."""
    p = logrank_p([r.t_all for r in c.fig15], [r.t_all for r in c.shapes[DEFAULT_SHAPE]],
                  c.cycles)  # fmt: skip
    return p, p < SIGNIFICANCE


def size_under_shapes(c: Claims) -> tuple[dict[str, float], bool]:
    """Item 2: under each shape at h = 3, fig15_large against fig14_medium (log-rank p), and
    whether the large are sooner under every one."""
    p = {s: logrank_p(c.fig15_shapes[s], [r.t_all for r in c.shapes[s]], c.cycles)
         for s in SHAPES}  # fmt: skip
    return p, all(v < SIGNIFICANCE for v in p.values())


def at_the_top(c: Claims) -> dict[str, tuple[float, float, bool]]:
    """Item 3: per scenario, the share of intruders visible from above at the last cycle, the
    share at the surface near the walls, and whether at least 90 % are visible and most are
    near the walls."""
    out = {}
    for name, runs in (("fig14_medium", c.shapes[DEFAULT_SHAPE]), ("fig15_large", c.fig15)):
        visible = float(np.mean([r.visible for r in runs]))
        walls = float(np.mean([r.near_walls for r in runs]))
        out[name] = (visible, walls, visible >= 0.9 and walls > 0.5)
    return out


@dataclass(frozen=True)
class Fig16:
    medians: dict[tuple[str, int], float]
    rises: dict[str, list[float]]  # median(h + 1) / median(h) - 1 for h = 2..4
    p_5_vs_2: dict[str, float]
    large_below: list[int]  # the h in 2..5 where large's median is below medium's

    @property
    def monotone(self) -> bool:
        return all(r <= 0.10 for rs in self.rises.values() for r in rs)  # NaN: False

    @property
    def holds(self) -> bool:
        return (self.monotone and all(p < SIGNIFICANCE for p in self.p_5_vs_2.values())
                and self.large_below == [2, 3, 4, 5])  # fmt: skip


def fig16(c: Claims) -> Fig16:
    """Item 4: medians, their rises from one h to the next over 2..5, h = 5 against h = 2 by
    the log-rank test, and large against medium."""
    names = ("fig14_medium", "fig15_large")
    medians = {k: median_value(v) for k, v in c.fig16.items()}
    rises = {}
    for n in names:
        # a censored median (inf) gives NaN, which fails the claim
        with np.errstate(invalid="ignore"):
            rises[n] = [float(np.float64(medians[n, h + 1]) / medians[n, h] - 1)
                        for h in (2, 3, 4)]  # fmt: skip
    p = {n: logrank_p(c.fig16[n, 5], c.fig16[n, 2], c.cycles) for n in names}
    below = [h for h in (2, 3, 4, 5) if medians["fig15_large", h] < medians["fig14_medium", h]]
    return Fig16(medians, rises, p, below)


def uniform_roll(c: Claims) -> tuple[tuple[float, float], bool]:
    """Item 5: under a uniform lift, the windowed roll (mean, se) within noise and at most half
    a row (the cross-check's threshold for a roll)."""
    m, se = mean_se([r.windowed_roll for r in c.shapes["uniform"]])
    return (m, se), abs(m) <= NOISE_SE * se and abs(m) <= 0.5


def uniform_mass_roll(c: Claims) -> tuple[float, float]:
    """Item 5, reported: the uniform lift's 200-cycle mass-weighted centre minus walls (mean,
    se over seeds), which counts the intruders' rise under the middle."""
    return mean_se([r.centre_up - r.wall_up for r in c.shapes["uniform"]])


@dataclass(frozen=True)
class Fig12:
    upper: tuple[float, float]  # share in the bed's upper quarter at 0 and at the end
    lowest: tuple[float, float]
    middle: tuple[float, float]

    @property
    def holds(self) -> bool:
        """The upper group grows past 40 % and the middle empties; the paper's group left in
        the lowest quarter is reported, not a target (its own lift rule made it, and in
        experiments every large particle rises)."""
        return (self.upper[1] >= 0.4 and self.upper[1] > self.upper[0]
                and self.middle[1] <= 0.5 * self.middle[0])  # fmt: skip


def fig12(c: Claims) -> Fig12:
    """Item 6: the shares of intruder centres in the bed's upper quarter, lowest quarter and
    middle half, at cycle 0 and at the end."""

    def shares(z: np.ndarray) -> tuple[float, float, float]:
        return (
            float(np.mean(z >= 0.75)),
            float(np.mean(z < 0.25)),
            float(np.mean((z >= 0.25) & (z < 0.75))),
        )

    a, b = shares(c.fig12[0]), shares(c.fig12[1])
    return Fig12((a[0], b[0]), (a[1], b[1]), (a[2], b[2]))


# ---------------------------------------------------------------- sensitivity (item 7)

#: Every rule parameter of ``dynamics`` halved and doubled around its default (the middle
#: value); ``quiet_substeps`` halved rounds up to 2; the paper's synchronous update as one
#: more row (item 8).
SENSITIVITY = (
    *COLLISION_SENSITIVITY,  # restitution and friction, as the Calibration section varies them
    # the capped fall, then the default halved and doubled
    ("max_speed", (CAPPED_MAX_SPEED, 1500, 3000, 6000)),
    ("angle_of_repose", (12.0, 24.0, 48.0)),
    ("quiet_substeps", (2, 3, 6)),
    # the lag off, halved, the default and 0.75 for its double (a lag of 1 never lands)
    ("intruder_lag", (0.0, 0.25, 0.5, 0.75)),
    ("fall", FALL_MODES),
)
SENSITIVITY_SEEDS = CALIBRATION_SEEDS[:8]


@dataclass(frozen=True)
class Sensitivity:
    """The figures under one value of one parameter, on ``SENSITIVITY_SEEDS``."""

    parameter: str
    value: float | str
    fig14_t_all: float
    fig15_t_all: float
    growth: float  # fig14_medium, median centre growth, rows
    walls_minus_centre: float  # fig14_medium, rows
    near_walls: float  # fig14_medium, share at the end
    fig12_upper: float  # share in the upper quarter at the end
    fig12_lowest: float


def sensitivity_row(parameter: str, value: float | str, seeds: range = SENSITIVITY_SEEDS,
                    cycles: int = CYCLES) -> Sensitivity:  # fmt: skip
    """Figs 12, 14 and 15 with ``dynamics.<parameter> = value``."""
    change = {parameter: value}
    r14 = runs_of(load_scenario("fig14_medium").with_dynamics(**change), seeds, cycles)
    r15 = runs_of(load_scenario("fig15_large").with_dynamics(**change), seeds, cycles)
    z = fig12_final_heights(seeds, cycles, **change)
    return Sensitivity(
        parameter, value,
        median_value([r.t_all for r in r14]), median_value([r.t_all for r in r15]),
        float(np.nanmedian([r.growth for r in r14])),
        float(np.mean([r.wall_up - r.centre_up for r in r14])),
        float(np.mean([r.near_walls for r in r14])),
        float(np.mean(z >= 0.75)), float(np.mean(z < 0.25)),
    )  # fmt: skip


def sensitivity(seeds: range = SENSITIVITY_SEEDS, cycles: int = CYCLES) -> list[Sensitivity]:
    return [sensitivity_row(p, v, seeds, cycles) for p, values in SENSITIVITY for v in values]


def sensitivity_markdown(rows: list[Sensitivity], seeds: range, cycles: int) -> str:
    default = {f: getattr(load_scenario("fig14_medium").dynamics, f) for f, _ in SENSITIVITY}
    lines = ["### 7. Every rule parameter halved and doubled", "",
             f"Calibration seeds {seeds.start}..{seeds.stop - 1}, {cycles} cycles; the "
             "default value is marked (`friction`'s default is 0, which halving and doubling "
             "leave alone: its rows are the first release's 0.2 and half of it; `restitution` "
             "doubled is 1, under which no bed settles without friction: 0.75 stands in). T_all: "
             "medians "
             "(fig14_medium, fig15_large); growth, walls − centre and near walls: "
             "fig14_medium as in items 1 and 3; Fig 12: shares of intruder centres in the "
             "bed's upper and lowest quarters at the end.", "",
             "| parameter | value | fig14 T_all | fig15 T_all | growth | walls − centre "
             "| near walls | fig12 upper | fig12 lowest |",
             "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]  # fmt: skip
    for r in rows:
        mark = " (default)" if r.value == default[r.parameter] else ""
        lines.append(f"| `{r.parameter}` | {r.value}{mark} | {_t(r.fig14_t_all, cycles)} | "
                     f"{_t(r.fig15_t_all, cycles)} | {r.growth:+.1f} | "
                     f"{r.walls_minus_centre:+.2f} | {r.near_walls:.0%} | {r.fig12_upper:.0%} | "
                     f"{r.fig12_lowest:.0%} |")  # fmt: skip
    return "\n".join(lines + [""])


# ---------------------------------------------------------------- every fall (item 8)


TABLE_COLUMNS = (
    "1: up, convects, ratio | 1: growth, beyond uniform | 1 | 2: Fig 14 | "
    "2: Fig 15 sooner (each shape) | 3: visible, walls | 4: Fig 16 medium | "
    "4: Fig 16 large | 4 | 5: uniform roll | "
    f"5: windowed roll, `{DEFAULT_SHAPE}` | 6: upper, lowest, middle"
)
TABLE_KEY = (
    "Item 1: every shape's intruders up with at most 10 % censored, each convecting, "
    "the spread of T_all; the median centre growth of each shape and beyond the "
    "uniform lift's (rows; at least 1, and 2 beyond) and the item's verdict; item 2: "
    "Fig 14's median T_all, and Fig 15 sooner than Fig 14 under each shape (log-rank); "
    "item 3: visible / near the walls, fig14_medium; item 4: Fig 16's medians at "
    "h = 2..5 and its three conditions; item 5: the uniform lift's windowed roll "
    "(and its 200-cycle centre − walls); the default shape's windowed roll beyond the "
    "uniform lift's; item 6: Fig 12's upper quarter, lowest quarter (reported) and "
    "middle half at the end."
)


def claims_row(label: str, c: Claims) -> str:
    """One row of the every-claim tables (items 8 and 9)."""
    cycles = c.cycles
    rows, ratio, ok1 = profile_robustness(c)
    shapes_ok = all(r.every_one_up == 1.0 and r.censored <= 0.1 and r.convects
                    for r in rows) and ratio <= 2.0  # fmt: skip
    growth = ", ".join(f"{r.growth:+.1f} ({r.growth_over_uniform:+.1f})" for r in rows)
    m14, _, ok14 = fig14_time(c)
    p_size, ok_size = size_under_shapes(c)
    top = at_the_top(c)["fig14_medium"]
    f16 = fig16(c)
    medium, large = (", ".join(_t(f16.medians[n, h], cycles) for h in (2, 3, 4, 5))
                     for n in ("fig14_medium", "fig15_large"))  # fmt: skip
    (um, _), ok_u = uniform_roll(c)
    us, _ = uniform_mass_roll(c)
    ds, ds_se = next(r for r in rows if r.shape == DEFAULT_SHAPE).windowed_roll
    f12 = fig12(c)
    sizes = ", ".join(f"{p_size[s]:.2g}" for s in SHAPES)
    return (f"| {label} | {_yes(shapes_ok)} (ratio {ratio:.2f}) | {growth} | "
            f"{_yes(ok1)} | {_t(m14, cycles)} ({_yes(ok14)}) | p {sizes} ({_yes(ok_size)}) | "
            f"{top[0]:.0%}, {top[1]:.0%} ({_yes(top[2])}) | {medium} | {large} | "
            f"{_yes(f16.holds)} | {um:+.2f} ({_yes(ok_u)}; 200-cycle {us:+.2f}) | "
            f"{ds:+.2f} ± {ds_se:.2f} | {f12.upper[1]:.0%}, "
            f"{f12.lowest[1]:.0%}, {f12.middle[1]:.0%} ({_yes(f12.holds)}) |")  # fmt: skip


def falls_markdown(by_fall: dict[str, Claims]) -> str:
    """Item 8: the claims under each value of ``dynamics.fall``, one row each, on the same
    test seeds (an evaluation: no parameter is chosen on it)."""
    any_run = next(iter(by_fall.values()))
    s, cycles = any_run.seeds, any_run.cycles
    lines = ["### 8. The claims under each fall", "",
             f"The runs above repeated with each value of `dynamics.fall` (test seeds "
             f"{s.start}..{s.stop - 1}, {cycles} cycles; each fall pours its own start beds, "
             "since the pour falls by the same rule); docs/model.md says what each is. "
             + TABLE_KEY, "", f"| fall | {TABLE_COLUMNS} |", "|" + " --- |" * 13]  # fmt: skip
    for fall, c in by_fall.items():
        lines.append(claims_row(f"`{fall}`" + (" (default)" if fall == Dynamics.fall else ""), c))
    return "\n".join(lines + [""])


def lag_markdown(by_lag: dict[float, Claims]) -> str:
    """Item 9: every claim with the intruder lag off (the default) and at the value set
    against the DEM (``LAG_CANDIDATE``), on the same test seeds, run once."""
    any_run = next(iter(by_lag.values()))
    s = any_run.seeds
    lines = ["### 9. The claims under the intruder lag", "",
             f"`dynamics.intruder_lag` off (the default) and at {LAG_CANDIDATE:g}, the value "
             "set against the DEM's per-tap rise of an intruder against its shell on "
             "calibration seeds (docs/crosscheck.md; no segregation time was looked at), on "
             f"test seeds {s.start}..{s.stop - 1}. " + TABLE_KEY, "",
             f"| intruder lag | {TABLE_COLUMNS} |", "|" + " --- |" * 13]  # fmt: skip
    for lag, c in by_lag.items():
        lines.append(claims_row(f"{lag:g}" + (" (default)" if lag == Dynamics.intruder_lag
                                              else ""), c))  # fmt: skip
    return "\n".join(lines + [""])


# ---------------------------------------------------------------- the report


def _yes(flag: bool) -> str:
    return "holds" if flag else "**fails**"


def _t(m: float, cap: int) -> str:
    return f"> {cap}" if not np.isfinite(m) else f"{m:g}"


def report(seeds: int, cycles: int, images: Path) -> str:
    """The Claims section of docs/reproduction.md, with its pictures."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from seg_env.lab.crosscheck import displacement_arrows

    c = run_claims(seeds, cycles)
    s = c.seeds
    lines = ["## Claims on unseen seeds", "",
             f"`seg_env.lab.claims`, test seeds {s.start}..{s.stop - 1} ({len(s)} per set of runs"
             + ("" if len(s) >= CLAIM_SEEDS else f"; fewer than the {CLAIM_SEEDS} the claims "
                "ask for, so no verdict here stands") + "), "
             f"{cycles} cycles; `tests/test_claims.py` checks the same numbers. Sets of "
             "segregation times are compared by scipy's one-sided log-rank test, which counts "
             f"censored runs (p < {SIGNIFICANCE}); displacements against {NOISE_SE} standard "
             "errors over seeds.", "",
             "### 1. The lift profile's shape (fig14_medium, h = 3, about h/3 at the walls)", "",
             "Centre growth: median over seeds of `measures.centre_over_edges` at the end minus "
             "at cycle 0. Up beyond compaction: the middle third's mass-weighted rise minus "
             "that under a uniform lift of 3 on the same seeds; walls − centre: the 5 wall "
             "columns' displacement minus the middle third's, minus the same under the uniform "
             "lift (rows, mean ± se over seeds); windowed roll: the small grains' middle third "
             "minus the wall columns' displacement summed over 10-cycle windows from cycle "
             f"{measures.ROLL_FROM} (`measures.windowed_flow`), minus the same under the "
             "uniform lift; central upflow: the middle third's alone (reported). A shape "
             f"convects when all three clear {NOISE_SE} standard errors. The centre growth "
             "must be at least 1 row and at least 2 rows more than the uniform lift's "
             f"(beyond uniform). The default shape is `{DEFAULT_SHAPE}`.", "",
             "| shape | every intruder up | centre growth | beyond uniform | up beyond "
             "compaction | walls − centre | windowed roll | central upflow | median T_all | "
             "censored | claim |",
             "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: "
             "| --- |"]  # fmt: skip
    rows, ratio, ok = profile_robustness(c)
    for r in rows:
        lines.append(f"| `{r.shape}` | {r.every_one_up:.0%} | {r.growth:+.1f} | "
                     f"{r.growth_over_uniform:+.1f} | "
                     f"{r.extra_up[0]:+.2f} ± {r.extra_up[1]:.2f} | {r.walls_minus_centre[0]:+.2f}"
                     f" ± {r.walls_minus_centre[1]:.2f} | {r.windowed_roll[0]:+.2f} ± "
                     f"{r.windowed_roll[1]:.2f} | {r.central_upflow[0]:+.2f} ± "
                     f"{r.central_upflow[1]:.2f} | {_t(r.median_t_all, cycles)} | "
                     f"{r.censored:.0%} | {_yes(r.holds)} |")  # fmt: skip
    lines += ["", f"Largest over smallest median T_all across the shapes: {ratio:.2f} (at most "
              f"2). Item 1 {_yes(ok)}.", ""]  # fmt: skip
    m, cens, ok14 = fig14_time(c)
    p15, ok15 = fig15_sooner(c)
    lines += ["### 2. Fig 14 and Fig 15", "",
              f"- Fig 14 median T_all {_t(m, cycles)} cycles, {cens:.0%} censored (the paper: "
              f"all four up by about 40; the claim: 20..60, at most 10 % censored): "
              f"{_yes(ok14)}.",
              f"- Fig 15 sooner than Fig 14: log-rank p = {p15:.2g} ({_yes(ok15)}); medians "
              f"{_t(median_value([r.t_all for r in c.fig15]), cycles)} and {_t(m, cycles)}.",
              "- Under each shape at h = 3, fig15_large sooner than fig14_medium: log-rank p "
              + ", ".join(f"{s} {v:.2g}" for s, v in size_under_shapes(c)[0].items())
              + f" ({_yes(size_under_shapes(c)[1])}).",
              "", "### 3. Where the intruders end", "",
              f"After {cycles} cycles: the share of intruders visible from above, and the share "
              "at the surface near a wall (`measures.near_walls`: at most one intruder's width "
              "of bed between it and the wall).", "",
              "| scenario | visible | at the surface near the walls | claim (≥ 90 %, most) |",
              "| --- | ---: | ---: | --- |"]  # fmt: skip
    for name, (vis, walls, held) in at_the_top(c).items():
        lines.append(f"| `{name}` | {vis:.0%} | {walls:.0%} | {_yes(held)} |")
    lines += ["", "The same at each centre lift h (reported; the claim reads h = 3): visible, "
              "near the walls.", "",
              "| scenario | " + " | ".join(f"h = {h}" for h in TOP_AMPLITUDES) + " |",
              "| --- |" + " ---: |" * len(TOP_AMPLITUDES)]  # fmt: skip
    for name in ("fig14_medium", "fig15_large"):
        lines.append(f"| `{name}` | " + " | ".join(
            f"{c.top_by_h[name, h][0]:.0%}, {c.top_by_h[name, h][1]:.0%}"
            for h in TOP_AMPLITUDES) + " |")  # fmt: skip
    f16 = fig16(c)
    lines += [
        "",
        "### 4. Fig 16",
        "",
        "| h | medium median T_all | large median T_all |",
        "| ---: | ---: | ---: |",
    ]
    for h in AMPLITUDES:
        lines.append(f"| {h} | {_t(f16.medians['fig14_medium', h], cycles)} | "
                     f"{_t(f16.medians['fig15_large', h], cycles)} |")  # fmt: skip
    lines.append("")
    for n in ("fig14_medium", "fig15_large"):
        rises = ", ".join(f"{h}->{h + 1}: {r:+.0%}" for h, r in zip((2, 3, 4), f16.rises[n],
                                                                   strict=True))  # fmt: skip
        lines.append(
            f"- `{n}`: rise of the median from one h to the next (at most +10 %): "
            f"{rises}; h = 5 sooner than h = 2, log-rank p = {f16.p_5_vs_2[n]:.2g}."
        )
    lines += [f"- Large below medium at h = {', '.join(map(str, f16.large_below)) or 'none'} "
              f"(of 2..5). Item 4 {_yes(f16.holds)}.", ""]  # fmt: skip
    (um, use), ok_u = uniform_roll(c)
    steady = uniform_mass_roll(c)
    for draw, name, what in ((displacement_arrows, "claims_convection.png", ""),
                             (flow_arrows, "claims_flow.png", ": the flow")):  # fmt: skip
        fig, axes = plt.subplots(1, 2, figsize=(9, 3.2), sharey=True)
        draw(c.shapes[DEFAULT_SHAPE], axes[0], f"`{DEFAULT_SHAPE}` profile, h = 3{what}")
        draw(c.shapes["uniform"], axes[1], f"uniform lift, h = 3{what}")
        axes[0].set_ylabel("height (cell widths)")
        fig.tight_layout()
        fig.savefig(images / name, dpi=100)
        plt.close(fig)
    lines += [
        "### 5. Convection",
        "",
        f"Mean displacement over {cycles} cycles by starting place, all seeds; the "
        "wall-friction rows of item 1 give its numbers. Under the uniform lift the windowed "
        f"roll is {um:+.2f} ± {use:.2f} rows: {'no roll' if ok_u else 'a roll'} "
        f"({_yes(ok_u)}; within {NOISE_SE} standard errors of 0 and at most 0.5 rows); its "
        f"{cycles}-cycle mass-weighted centre − walls, which counts the intruders' rise "
        f"under the middle, {steady[0]:+.2f} ± {steady[1]:.2f}.",
        "",
        "![convection](images/claims_convection.png)",
        "",
        "The same as a flow: the small grains' mean displacement over each 10-cycle window from "
        f"cycle {measures.ROLL_FROM}, binned by where they start the window, summed over the "
        "windows and averaged over the seeds (what the windowed roll reads), drawn at half "
        "length. The net displacement above sees little of a roll that turns over within the "
        "200 cycles. Under the wall layer the grains rise just inside the layer, at the step "
        "between the two lifts, and sink at the walls; the middle barely moves (the central "
        "upflow of item 1).",
        "",
        "![flow](images/claims_flow.png)",
        "",
    ]
    f12 = fig12(c)
    fig, ax = plt.subplots(figsize=(6, 3.2))
    for z, label in ((c.fig12[0], "cycle 0"), (c.fig12[1], f"cycle {cycles}")):
        ax.hist(z, bins=20, range=(0, 1.3), histtype="step", linewidth=1.5, label=label)
    ax.set_xlabel("intruder centre height / bed height")
    ax.set_ylabel("intruders")
    ax.set_title(f"fig12_no_friction, {len(s)} seeds", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(images / "claims_fig12.png", dpi=100)
    plt.close(fig)
    lines += ["### 6. Fig 12 (no wall friction, uniform h = 4)", "",
              "| share of intruder centres | cycle 0 | cycle " + str(cycles) + " | claim |",
              "| --- | ---: | ---: | --- |",
              f"| upper quarter | {f12.upper[0]:.0%} | {f12.upper[1]:.0%} | at least 40 %, and "
              "more than at 0 |",
              f"| lowest quarter | {f12.lowest[0]:.0%} | {f12.lowest[1]:.0%} | at least 10 % |",
              f"| middle half | {f12.middle[0]:.0%} | {f12.middle[1]:.0%} | at most half its "
              "share at 0 |", "", f"Item 6 {_yes(f12.holds)}.", "",
              "![fig12 histograms](images/claims_fig12.png)", ""]  # fmt: skip
    lines.append(sensitivity_markdown(sensitivity(SENSITIVITY_SEEDS, cycles), SENSITIVITY_SEEDS,
                                      cycles))  # fmt: skip
    by_fall = {
        f: c if f == Dynamics.fall else run_claims(seeds, cycles, fall=f) for f in FALL_MODES
    }
    lines.append(falls_markdown(by_fall))
    by_lag = {
        Dynamics.intruder_lag: c,
        LAG_CANDIDATE: run_claims(seeds, cycles, intruder_lag=LAG_CANDIDATE),
    }
    lines.append(lag_markdown(by_lag))
    return "\n".join(lines)
