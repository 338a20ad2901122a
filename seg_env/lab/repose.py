"""Surface flow and the angle of repose, measured: the point-poured pile and the tapped heaps.

Shared by the tests (``tests/test_flow.py``) and ``seg-env reproduce flow``. Every run is on
the test seeds (:mod:`seg_env.lab.seeds`); the rule's parameter ``dynamics.angle_of_repose`` was
not chosen on them (its default, 24 degrees, is the middle of the range of dry glass beads,
``../shared/PHYSICS.md``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from seg_env import render
from seg_env.engine import Simulation
from seg_env.engine.args import repose_angle, repose_window
from seg_env.lab import measures
from seg_env.lab.seeds import first_test_seeds
from seg_env.scenario import Dynamics, Scenario, load_scenario

DEFAULT_ANGLE = Dynamics.angle_of_repose
#: The sensitivity values: half and double the default.
ANGLES = (DEFAULT_ANGLE / 2, DEFAULT_ANGLE, DEFAULT_ANGLE * 2)
CONE = "pile_cone"
#: The tapped heaps: scenarios and lift profile shapes (Fig 13 read as a 4-column wall layer,
#: the bundled default, and as a linear taper), both at h = 3 with a third of it at the walls.
HEAP_SCENARIOS = ("fig14_medium", "pile_small")
HEAP_SHAPES = ("wall_layer", "linear")
HEAP_AMPLITUDE = 3
HEAP_EDGE_RATIO = 0.34
HEAP_CYCLES = (100, 200)


def with_angle(scenario: Scenario, angle: float) -> Scenario:
    """``scenario`` with ``dynamics.angle_of_repose = angle`` degrees."""
    return scenario.with_dynamics(angle_of_repose=angle)


def with_shape(scenario: Scenario, shape: str) -> Scenario:
    """``scenario`` under a lift of ``shape`` at h = 3, a third of it at the walls."""
    return scenario.with_profile(shape=shape, amplitude=HEAP_AMPLITUDE, edge_ratio=HEAP_EDGE_RATIO)


def cone(angle: float, seed: int) -> dict:
    """The snapshot of ``pile_cone`` poured with an angle of repose of ``angle`` degrees."""
    return Simulation(with_angle(load_scenario(CONE), angle), seed=seed).snapshot()


def cone_angle(snapshot: dict) -> float:
    """Mean of the two flank angles of a poured cone, degrees."""
    return float(np.nanmean(measures.flank_angles(snapshot)))


@dataclass(frozen=True)
class HeapRun:
    """One tapped bed: per cycle of ``HEAP_CYCLES``, the centre's growth over the edges since
    cycle 0 (rows, :func:`measures.centre_over_edges`) and the two flank angles fitted over
    the columns topped by small grains (degrees; NaN where a flank has too few points)."""

    scenario: str
    shape: str
    angle: float
    seed: int
    growth: tuple[float, ...]
    flanks: tuple[tuple[float, float], ...]


def tapped_heap(name: str, shape: str, seed: int, angle: float = DEFAULT_ANGLE,
                cycles: tuple[int, ...] = HEAP_CYCLES) -> tuple[HeapRun, dict]:  # fmt: skip
    """Tap ``name`` under ``shape`` from its start bed; the measures at ``cycles`` and the last
    snapshot."""
    sim = Simulation(with_shape(with_angle(load_scenario(name), angle), shape), seed=seed)
    start = measures.centre_over_edges(sim.snapshot())
    growth, flanks = [], []
    snap = sim.snapshot()
    for stop in cycles:
        sim.run(stop - sim.cycle)
        snap = sim.snapshot()
        growth.append(measures.centre_over_edges(snap) - start)
        flanks.append(measures.flank_angles(snap, small_topped=True))
    return HeapRun(name, shape, angle, seed, tuple(growth), tuple(flanks)), snap


def steepest(runs: list[HeapRun], k: int) -> float:
    """The steepest flank at the ``k``-th measured cycle over ``runs`` (NaN if none)."""
    values = [a for r in runs for a in r.flanks[k] if np.isfinite(a)]
    return max(values) if values else float("nan")


def report(seeds: int, images: Path) -> str:
    """The Surface flow section of docs/reproduction.md."""
    chosen = first_test_seeds(seeds)
    lines = ["## Surface flow and the angle of repose", "",
             "Real piles and vibrated heaps stand at the material's angle of repose θ_r; on "
             "this lattice a grain held by its two lower neighbours stands on 60°. The rule "
             "of docs/model.md (Surface flow) makes a surface grain roll when the surface "
             "beyond it falls away more steeply than θ_r. Test seeds "
             f"{chosen.start}..{chosen.stop - 1}.", "",
             "### The point-poured pile", "",
             f"`{CONE}`: small grains released one per sub-step from a one-column source at "
             "the centre; the flanks are what the rule leaves. Angle: the mean of the two "
             "flanks (`measures.flank_angles`, fitted between 20 % and 80 % of the peak).", "",
             "| θ_r | the rule's window W, drop d | its steepest stable slope | poured cone "
             "(mean ± sd over seeds) | cone − θ_r |",
             "| ---: | --- | ---: | ---: | ---: |"]  # fmt: skip
    for angle in ANGLES:
        window, drop = repose_window(angle)
        values = []
        for seed in chosen:
            snap = cone(angle, seed)
            values.append(cone_angle(snap))
            if seed == chosen[0] and angle == DEFAULT_ANGLE:
                path = images / "flow_cone.png"
                render.write_png(path, render.frame(snap, scale=4))
        mean, sd = float(np.mean(values)), float(np.std(values))
        lines.append(f"| {angle:g}° | {window}, {drop} | {repose_angle(window, drop):.1f}° | "
                     f"{mean:.1f}° ± {sd:.1f}° | {mean - angle:+.1f}° |")  # fmt: skip
    lines += ["", "![poured cone](images/flow_cone.png)", "",
              "### Tapped heaps", "",
              f"Lift h = {HEAP_AMPLITUDE} at the centre and {HEAP_EDGE_RATIO:g} h at the walls, "
              "read as the bundled 4-column wall layer and as a linear taper. Growth: the "
              "centre's mean surface height over the outer thirds' (columns topped by small "
              "grains), minus the same at cycle 0, median over seeds; flanks: fitted over the "
              "columns topped by small grains, the steepest over seeds and both sides "
              "(NaN: no flank with enough points, a flat bed).", "",
              "| scenario | lift | θ_r | growth at 100 (rows) | at 200 | steepest flank at "
              "100 | at 200 |",
              "| --- | --- | ---: | ---: | ---: | ---: | ---: |"]  # fmt: skip
    pictures = []
    for name in HEAP_SCENARIOS:
        for shape in HEAP_SHAPES:
            for angle in ANGLES if shape == "wall_layer" else (DEFAULT_ANGLE,):
                runs = []
                for seed in chosen:
                    run, snap = tapped_heap(name, shape, seed, angle)
                    runs.append(run)
                    if seed == chosen[0] and angle == DEFAULT_ANGLE:
                        picture = f"flow_{name}_{shape}.png"
                        render.write_png(images / picture, render.frame(snap, scale=4))
                        pictures.append(picture)
                g100 = float(np.median([r.growth[0] for r in runs]))
                g200 = float(np.median([r.growth[1] for r in runs]))
                lines.append(f"| `{name}` | {shape} | {angle:g}° | {g100:+.1f} | {g200:+.1f} | "
                             f"{steepest(runs, 0):.1f}° | {steepest(runs, 1):.1f}° |")  # fmt: skip
    lines += [
        "",
        f"After {HEAP_CYCLES[-1]} cycles, seed " + str(chosen[0]) + ", θ_r = "
        f"{DEFAULT_ANGLE:g}° (" + ", ".join(pictures) + "):",
        "",
        " ".join(f"![{p}](images/{p})" for p in pictures),
        "",
    ]
    return "\n".join(lines)
