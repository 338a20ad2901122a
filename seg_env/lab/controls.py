"""The uniform-lift control: a uniform lift moves the whole container up and back down, so it
must not shape the bed (docs/model.md, Lift; ``seg-env reproduce controls``).

Each run lifts every column by the same h for a number of cycles from the scenario's initial
bed and measures, between the first and the last bed:

- ``heap``: the growth of :func:`seg_env.measures.centre_over_edges`, rows;
- ``centre_dz`` / ``wall_dz``: :func:`seg_env.measures.band_displacement` of the middle third
  of the columns and of the ``WALL_COLUMNS`` columns by each wall (their mean), rows: a
  convection roll raises the one and sinks the other;
- ``drift``: the intruders' mean sideways displacement, columns (NaN without intruders);
- ``left_minus_right``: the growth of the mean surface of the left third minus the right
  third's, rows (``poured_left_minus_right``: its value in the initial bed, which the pour
  leaves, not the lift);
- ``intruder_split``: the intruders' share left of the middle minus the share right of it (0
  in the layered initial beds).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from functools import partial

import numpy as np

from seg_env import metrics
from seg_env.backend import map_seeds
from seg_env.engine import Simulation
from seg_env.lab import measures
from seg_env.scenario import Scenario, load_scenario

WALL_COLUMNS = 5  # the wall band of the tracers
CONTROL_SCENARIOS = ("fig14_medium", "fig15_large", "pile_small")
CONTROL_AMPLITUDES = (1, 2, 3, 4, 5)
CONTROL_CYCLES = 100
#: test seeds per scenario (the first N of ``seg_env.lab.seeds.TEST_SEEDS``; at least 16)
CONTROL_SEEDS = {"fig14_medium": 32, "fig15_large": 32, "pile_small": 16}


@dataclass(frozen=True)
class ControlRun:
    """What one uniform-lift run did to its bed (see the module docstring)."""

    heap: float
    centre_dz: float
    wall_dz: float
    drift: float
    left_minus_right: float
    intruder_split: float
    poured_left_minus_right: float
    windowed_roll: float  # measures.windowed_flow over the windows from cycle 50 to the end


def centre_and_wall(before: dict, after: dict) -> tuple[float, float]:
    """Mass-weighted vertical displacement (rows) of what started in the middle third of the
    columns, and the mean of that of the ``WALL_COLUMNS`` columns by each wall."""
    width = before["species"].shape[1] - 2
    third = width // 3
    centre, left, right = measures.band_displacement(
        before, after, [(third, width - third), (0, WALL_COLUMNS), (width - WALL_COLUMNS, width)]
    )
    return float(centre), float((left + right) / 2.0)


def control_run(scenario: Scenario | str, amplitude: int, seed: int, cycles: int) -> ControlRun:
    """``cycles`` cycles of a uniform lift of ``amplitude`` rows on ``scenario``'s bed."""
    scenario = load_scenario(scenario)
    sim = Simulation(scenario, seed=seed)
    width = sim.width
    before = sim.snapshot()
    lift = np.full(width, amplitude, np.int64)
    windows = []
    for k in range(1, cycles + 1):
        sim.run_cycle(lift)
        if k >= measures.ROLL_FROM and (k - measures.ROLL_FROM) % measures.ROLL_WINDOW == 0:
            windows.append(sim.snapshot())
    after = sim.snapshot()
    third = width // 3
    centre, wall = centre_and_wall(before, after)
    intruders = metrics.intruder_ids(before)
    x0 = measures.physical_x(before["particle_centre"][intruders])
    x1 = measures.physical_x(after["particle_centre"][intruders])
    middle = (width + 1.5) / 2.0  # between the first inner cell (x = 1) and the last (W + 1/2)
    split = float(np.mean(x1 < middle) - np.mean(x1 > middle)) if intruders.size else math.nan

    def left_minus_right(snapshot: dict) -> float:
        surface = metrics.surface_height(snapshot).astype(float)
        return float(surface[:third].mean() - surface[-third:].mean())

    return ControlRun(
        heap=measures.centre_over_edges(after) - measures.centre_over_edges(before),
        centre_dz=centre,
        wall_dz=wall,
        drift=float(np.mean(x1 - x0)) if intruders.size else math.nan,
        left_minus_right=left_minus_right(after) - left_minus_right(before),
        intruder_split=split,
        poured_left_minus_right=left_minus_right(before),
        windowed_roll=measures.windowed_flow(windows)[0],
    )


@dataclass(frozen=True)
class ControlSummary:
    """Means and standard errors over the seeds of one scenario and amplitude."""

    scenario: str
    amplitude: int
    seeds: int
    mean: ControlRun
    stderr: ControlRun
    runs: tuple[ControlRun, ...]  # one per seed, in seed order

    def roll(self) -> float:
        """Centre minus wall tracer displacement, rows (a roll up the middle is positive)."""
        return self.mean.centre_dz - self.mean.wall_dz


def summarise(name: str, amplitude: int, runs: list[ControlRun]) -> ControlSummary:
    """Mean and standard error of every measure over ``runs`` (NaN measures left out)."""
    values = np.array([[getattr(r, f.name) for f in fields(ControlRun)] for r in runs])
    mean = np.full(values.shape[1], np.nan)
    err = np.full(values.shape[1], np.nan)
    for j in range(values.shape[1]):
        col = values[:, j][np.isfinite(values[:, j])]
        if col.size:
            mean[j] = col.mean()
            err[j] = col.std(ddof=1) / math.sqrt(col.size) if col.size > 1 else math.nan
    return ControlSummary(
        name, amplitude, len(runs), ControlRun(*mean), ControlRun(*err), tuple(runs)
    )


def control_summary(
    scenario: Scenario | str, amplitude: int, seeds: range, cycles: int
) -> ControlSummary:
    """:func:`control_run` over ``seeds``, summarised."""
    scenario = load_scenario(scenario)
    runs = map_seeds(partial(control_run, scenario, amplitude, cycles=cycles), seeds)
    return summarise(scenario.name, amplitude, runs)


def pooled(summaries: list[ControlSummary], measure: str) -> tuple[float, float]:
    """Mean and standard error over the seeds of each seed's ``measure`` averaged over the
    summaries (amplitudes) given, which must share their seeds: runs from one seed share
    the initial bed, so they are not independent of each other."""
    per_seed = np.array([[getattr(r, measure) for r in s.runs] for s in summaries]).mean(axis=0)
    per_seed = per_seed[np.isfinite(per_seed)]
    if per_seed.size < 2:
        return math.nan, math.nan
    return float(per_seed.mean()), float(per_seed.std(ddof=1) / math.sqrt(per_seed.size))


def within(value: float, stderr: float, k: float = 2.0) -> bool:
    """|value| within ``k`` standard errors of zero (a zero error asks for exactly zero)."""
    if math.isnan(value):
        return True
    return abs(value) <= k * (0.0 if math.isnan(stderr) else stderr)


def control_markdown(summaries: list[ControlSummary], cycles: int, seeds: dict) -> str:
    """The control table of docs/reproduction.md; ``seeds``: test seeds per scenario."""
    counts = ", ".join(f"`{name}` {n}" for name, n in seeds.items())
    lines = ["## Control: a uniform lift builds no heap, drives no roll, favours no side", "",
             f"Every column lifted by the same h for {cycles} cycles from the initial bed, on "
             f"the first test seeds from 1000 ({counts}); means over the seeds ± "
             "standard error. Heap: growth of the middle third's surface over the outer "
             "thirds'. Centre / wall: mean vertical displacement of the mass that started in the "
             f"middle third / the {WALL_COLUMNS} columns by each wall (`band_displacement`). "
             "Drift: the intruders' mean sideways displacement. Left − right: the growth of the "
             "left third's mean surface over the right third's (the poured bed's own value, "
             "which the lift does not make, is the last column); split: the intruders' share "
             "left of the middle minus right of it. The targets (tests/"
             "test_controls.py): heap ≤ 1 row, |centre − wall| ≤ 1 row, |drift| ≤ 1 column, "
             "left − right and split within 2.39 standard errors of 0 pooled over h (each "
             "seed's mean over h = 1..5) and within 2.94 at each h: a family-wise 5 % level "
             "(docs/model.md, Seeds).",
             "",
             f"Windowed roll: the small grains' middle third minus the wall columns summed over "
             f"10-cycle windows from cycle {measures.ROLL_FROM} (`measures.windowed_flow`; "
             "target: within 2.5 standard errors of 0 and at most 0.5 rows).",
             "",
             "| scenario | h | heap | centre | wall | windowed roll | drift | left − right | "
             "split | poured left − right |",
             "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]  # fmt: skip

    def cell(m: float, e: float, unit: str = "") -> str:
        return "—" if math.isnan(m) else f"{m:+.2f} ± {e:.2f}{unit}"

    for s in summaries:
        m, e = s.mean, s.stderr
        lines.append(f"| `{s.scenario}` | {s.amplitude} | {cell(m.heap, e.heap)} | "
                     f"{cell(m.centre_dz, e.centre_dz)} | {cell(m.wall_dz, e.wall_dz)} | "
                     f"{cell(m.windowed_roll, e.windowed_roll)} | {cell(m.drift, e.drift)} | "
                     f"{cell(m.left_minus_right, e.left_minus_right)} | "
                     f"{cell(m.intruder_split, e.intruder_split)} | "
                     f"{cell(m.poured_left_minus_right, e.poured_left_minus_right)} |")  # fmt: skip
    return "\n".join(lines + [""])
