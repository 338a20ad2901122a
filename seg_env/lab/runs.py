"""The lab's runs of the engine: a bundled scenario with the default dynamics, and one tapped
bed timed to T_first / T_all, or sampled at checkpoints (Fig 12)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial

import numpy as np

from seg_env import metrics
from seg_env.backend import map_seeds
from seg_env.engine import Simulation
from seg_env.lab import measures
from seg_env.scenario import Dynamics, Scenario, load_scenario

#: The collision parameters varied about their defaults (the sensitivity tables of the
#: Calibration section and of the Claims' item 7). Restitution halved is 0.25; doubled it is 1,
#: no dissipation at all, and without the friction branch no bed settles (the pour's check
#: refuses it), so 0.75 stands in. Friction's default, 0, has no half or double: the first
#: release's 0.2 and its half.
COLLISION_SENSITIVITY = (("restitution", (0.25, 0.5, 0.75)), ("friction", (0.0, 0.1, 0.2)))
#: The default dynamics of the fall (docs/model.md): every run here uses them unless it says.
CALIBRATED = {"fall": Dynamics.fall}


def calibrated(name: str, **dynamics: float | str) -> Scenario:
    """A bundled scenario with the calibrated dynamics (and any ``dynamics`` overrides)."""
    return load_scenario(name).with_dynamics(**{**CALIBRATED, **dynamics})


@dataclass
class Run:
    """One recorded run: T_first / T_all (None: not reached by the cap) and the last bed."""

    seed: int
    t_first: int | None
    t_all: int | None
    heap: (
        float  # rows: growth of measures.centre_over_edges from the initial bed to the last quarter
    )
    final: dict


def run_until(scenario: Scenario, seed: int, cycles: int, stop_at_t_all: bool) -> Run:
    """Run up to ``cycles`` cycles of the scenario's profile, timing T_first and T_all; the
    heap is the growth of `measures.centre_over_edges`, averaged over the last quarter of the
    cycles run, from that of the initial bed (a poured bed is already about 2 rows higher in
    the middle)."""
    sim = Simulation(scenario, seed=seed)
    heap0 = measures.centre_over_edges(sim.snapshot())
    t_first = t_all = None
    heaps = []
    for k in range(1, cycles + 1):
        sim.run_cycle()
        snap = sim.snapshot()
        top = metrics.intruders_at_surface(snap)
        if t_first is None and top.any():
            t_first = k
        if t_all is None and top.size and top.all():
            t_all = k
            if stop_at_t_all:
                break
        if k > cycles * 3 // 4:
            heaps.append(measures.centre_over_edges(snap))
    heap = float(np.nanmean(heaps)) - heap0 if np.isfinite(heaps).any() else float("nan")
    return Run(seed, t_first, t_all, heap, sim.snapshot())


def t_all_times(scenario: Scenario, seeds: range, cycles: int) -> list[int | None]:
    """T_all of each seed's run, stopped there (None: not reached by ``cycles``)."""
    runs = map_seeds(partial(run_until, scenario, cycles=cycles, stop_at_t_all=True), seeds)
    return [r.t_all for r in runs]


def fig12_heights(
    seed: int, checkpoints: tuple[int, ...], **dynamics: float | str
) -> tuple[dict[int, np.ndarray], dict]:
    """Intruder centre heights / bed height of ``fig12_no_friction`` at each checkpoint, and
    the bed at the last one."""
    sim = Simulation(calibrated("fig12_no_friction", **dynamics), seed=seed)
    heights = {}
    for k in range(max(checkpoints) + 1):
        if k in checkpoints:
            snap = sim.snapshot()
            heights[k] = metrics.centre_heights(snap)[metrics.intruder_ids(snap)] / (
                metrics.bed_height(snap)
            )
        if k < max(checkpoints):
            sim.run_cycle()
    return heights, sim.snapshot()


def fig12_final_heights(seeds: range, cycles: int, **dynamics: float | str) -> np.ndarray:
    """:func:`fig12_heights` after ``cycles`` cycles, every seed's intruders in one array."""
    runs = map_seeds(partial(fig12_heights, checkpoints=(cycles,), **dynamics), seeds)
    return np.concatenate([heights[cycles] for heights, _ in runs])
