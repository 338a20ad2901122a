"""Surface flow and the angle of repose (docs/model.md, Surface flow), on the test seeds."""

from __future__ import annotations

import numpy as np
import pytest

from seg_env import Simulation, load_scenario, metrics
from seg_env.engine.args import repose_angle, repose_window
from seg_env.lab import measures
from seg_env.lab.repose import (
    DEFAULT_ANGLE,
    HEAP_SHAPES,
    cone,
    cone_angle,
    tapped_heap,
    with_angle,
)
from seg_env.lab.seeds import first_test_seeds

SEEDS = first_test_seeds(4)


def test_the_window_approximates_any_angle_within_a_degree_and_a_half():
    for angle in np.arange(0.0, 60.01, 0.25):
        window, drop = repose_window(float(angle))
        assert 4 <= window <= 16
        assert abs(repose_angle(window, drop) - angle) <= 1.5, angle


@pytest.mark.parametrize("angle", [DEFAULT_ANGLE, DEFAULT_ANGLE / 2, 36.0])
def test_the_poured_cone_stands_at_the_angle_of_repose(angle):
    for seed in SEEDS[:2]:
        got = cone_angle(cone(angle, seed))
        assert abs(got - angle) <= 3.0, f"seed {seed}: cone at {got:.1f}, angle {angle}"


def test_without_flow_the_cone_stands_steeper():
    """The rule, not the pour, sets the angle: at 60 degrees (the lattice's own) the same pour
    stands far steeper than at the default."""
    steep = cone_angle(cone(60.0, SEEDS[0]))
    assert steep > DEFAULT_ANGLE + 15.0


@pytest.fixture(scope="module")
def heaps():
    return {
        (name, shape): [tapped_heap(name, shape, seed)[0] for seed in SEEDS]
        for name in ("fig14_medium", "pile_small")
        for shape in HEAP_SHAPES
    }


@pytest.mark.parametrize("shape", HEAP_SHAPES)
def test_tapped_heaps_of_pile_small_grow_with_flanks_below_the_angle_of_repose(heaps, shape):
    for run in heaps["pile_small", shape]:
        for k, cycle in enumerate((100, 200)):
            flanks = [a for a in run.flanks[k] if np.isfinite(a)]
            assert flanks, f"seed {run.seed}, cycle {cycle}: no flank"
            assert max(flanks) < DEFAULT_ANGLE + 3.0, (run.seed, cycle, run.flanks[k])
            assert run.growth[k] >= 2.0, (run.seed, cycle, run.growth[k])


@pytest.mark.xfail(strict=True, reason="fig14_medium's growth is under 2 rows on some seeds and "
                   "at cycle 100 (median at 200: +2.1 wall layer, +2.7 linear)")  # fmt: skip
@pytest.mark.parametrize("shape", HEAP_SHAPES)
def test_tapped_heaps_of_fig14_medium_grow_with_flanks_below_the_angle_of_repose(heaps, shape):
    """The same is asked of fig14_medium, on every seed at cycles 100 and 200. Since the
    lift became a translation and the fall's speed uncapped its shallow bed heaps, a
    median +2.7 rows in 200 cycles under the linear taper and +2.1 under the wall layer (the
    claims' 32 test seeds), but not on every seed or by cycle 100 (docs/model.md, Surface
    flow; reproduction.md, Tapped heaps)."""
    growth = [g for run in heaps["fig14_medium", shape] for g in run.growth]
    assert min(growth) >= 2.0, f"growth over the edges: {np.round(growth, 1).tolist()} rows"


def test_a_grain_on_a_steep_slope_rolls_down_it():
    """A hand-built 60-degree staircase of single grains (the lattice's own angle) slumps to
    the angle of repose when it settles; at 60 degrees it stands."""
    columns = 16
    data = {
        "name": "staircase",
        "container": {"width": 30, "height": 20, "headroom": 4,
                      "profile": {"shape": "uniform", "amplitude": 0}},
        "particles": [{"species": "small", "count": 0}],
        "initial": {"method": "explicit"},
    }  # fmt: skip
    positions = [[r, c] for c in range(columns) for r in range(max(0, columns - 2 * c) // 2 + 1)
                 if r < 8]  # fmt: skip
    data["particles"][0]["count"] = len(positions)
    data["particles"][0]["positions"] = positions
    stands = Simulation(with_angle(load_scenario(data), 60.0), seed=SEEDS[0]).snapshot()
    slumps = Simulation(load_scenario(data), seed=SEEDS[0]).snapshot()
    assert metrics.surface_height(stands).max() > metrics.surface_height(slumps).max()
    left, right = measures.flank_angles(slumps)
    assert right < DEFAULT_ANGLE + 3.0


def one_sided_decisions(kind: int) -> tuple[int, int]:
    """On mirror-symmetric plateaus (every row's cells within a doubled-x half-width of the
    particle's centre, and the floor rows full), how often the window reads a different drop
    East and West of a particle of table index ``kind``; and how many beds were tried."""
    from seg_env.codes import VOID, WALL
    from seg_env.engine.steps import surface_drop
    from seg_env.engine.templates import shape_tables

    tables = shape_tables((0, 7, 13))
    height, width = 40, 81
    found = tried = 0
    for angle in (12.0, 24.0, 36.0):
        window, _ = repose_window(angle)
        for par in (0, 1):
            r0, c0 = 20 + par, 40
            ext = tables.extent[kind, par]
            low = r0 + ext[0]
            x0 = 2 * c0 + par
            for half in range(4, 30):
                for floor in (2, low - 3, low - 5):
                    owner = np.full((height, width), VOID, np.int32)
                    owner[0, :] = owner[-1, :] = owner[:, 0] = owner[:, -1] = WALL
                    for r in range(1, low):
                        for c in range(1, width - 1):
                            if abs(2 * c + (r & 1) - x0) <= half or r <= floor:
                                owner[r, c] = 1
                    half_width = min(ext[3], -ext[2])  # as flow_step takes the edges
                    de = surface_drop(owner, low, par, c0 + half_width, window)
                    dw = surface_drop(owner, low, par, c0 - half_width, -window)
                    tried += 1
                    found += de != dw
    return found, tried


@pytest.mark.parametrize("kind", [0, 1, 2])  # a grain, a medium disk, a large disk
def test_the_window_reads_alike_on_both_sides(kind):
    found, tried = one_sided_decisions(kind)
    message = f"{found} of {tried} mirror-symmetric beds read one side deeper"
    assert tried > 400 and found == 0, message
