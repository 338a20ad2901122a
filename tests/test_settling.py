"""Every scenario's bed comes to rest, and a cycle without lift moves nothing."""

import re

import numpy as np
import pytest

from seg_env import Simulation, available_scenarios, codes, load_scenario
from seg_env.engine.state import settle


def step_once(sim: Simulation) -> tuple[int, int, bool]:
    return settle(sim.state, sim._work, sim.scenario.dynamics, 1, 1)


@pytest.mark.parametrize("name", available_scenarios())
def test_initial_bed_is_at_rest(name):
    sim = Simulation(name, seed=1)
    assert np.all(sim.state.centre[:, 0] >= 0), "every particle placed"
    assert np.all(sim.state.vdir == codes.REST)
    before = sim.get_state()
    n, moves, at_rest = step_once(sim)
    assert (n, moves, at_rest) == (1, 0, True)
    assert np.array_equal(before["owner"], sim.state.owner)
    assert before["rng"][0] == sim.state.rng[0], "a bed at rest draws no random numbers"


@pytest.mark.parametrize("name", ["fig14_medium", "fig15_large", "fig12_no_friction"])
def test_zero_lift_cycle_moves_nothing(name):
    sim = Simulation(name, seed=2)
    sim.run(3)  # an excited bed, settled again after each cycle
    before = sim.snapshot()
    stats = sim.run_cycle(np.zeros(sim.width, np.int64))
    assert stats.moves == 0 and stats.lifted == 0 and stats.at_rest
    after = sim.snapshot()
    assert np.array_equal(before["particle_id"], after["particle_id"])
    assert after["cycle"] == before["cycle"] + 1


def test_excited_cycles_come_to_rest_within_the_cap():
    sim = Simulation("fig14_medium", seed=0)
    stats = sim.run(30)
    assert all(s.substeps < sim.scenario.dynamics.max_substeps for s in stats)
    assert all(s.lifted > 0 and s.moves > 0 for s in stats)
    assert sum(s.at_rest for s in stats) >= 28


def test_layered_start_puts_intruders_on_the_floor():
    sim = Simulation("fig14_medium", seed=0)
    snap = sim.snapshot()
    intruder = snap["particle_species"] == codes.MEDIUM
    lowest = [np.nonzero(snap["particle_id"] == p)[0].min() for p in np.flatnonzero(intruder)]
    assert lowest == [1, 1, 1, 1]  # grid row 1 is the first row above the floor wall


def test_poured_pile_fills_from_the_floor():
    sim = Simulation(load_scenario("pile_small"), seed=0)
    heights = sim.state.centre[:, 0]
    assert heights.min() == 1
    # 5000 cells in 100 columns: a dense bed about 50 rows deep
    assert 48 <= heights.max() <= 70


def explicit(positions_small, positions_medium) -> dict:
    return {
        "name": "explicit_box",
        "container": {"width": 20, "height": 20, "headroom": 4},
        "particles": [
            {"species": "small", "positions": positions_small},
            {"species": "medium", "positions": positions_medium},
        ],
        "initial": {"method": "explicit"},
    }


def test_explicit_positions_are_placed_then_settle():
    sim = Simulation(explicit([[0, 0], [0, 1], [10, 15]], [[3, 8]]), seed=0)
    centres = sim.state.centre - 1  # inner coordinates
    assert centres[0].tolist() == [0, 0] and centres[1].tolist() == [0, 1]
    assert centres[3].tolist() == [3, 8]  # the medium was put on the floor: it stays
    assert centres[2, 0] == 0  # the small one dropped from row 10 to the floor
    assert np.all(sim.state.vdir == codes.REST)


@pytest.mark.parametrize(
    ("small", "medium", "where"),
    [
        ([[0, 0], [0, 0]], [[3, 8]], "particles[0].positions[1]"),  # two on one cell
        ([[3, 8]], [[3, 8]], "particles[1].positions[0]"),  # inside the medium
        ([[0, 25]], [[3, 8]], "particles[0].positions[0]"),  # beyond the wall
    ],
)
def test_bad_explicit_positions_are_rejected(small, medium, where):
    with pytest.raises(ValueError, match=re.escape(where)):
        Simulation(explicit(small, medium), seed=0)
