"""A seed gives one run, bit for bit; get_state / set_state continue it exactly."""

import numpy as np
import pytest

from seg_env import Simulation


def run_snapshots(name: str, seed: int, cycles: int) -> list[dict]:
    return snapshots_after_cycles(Simulation(name, seed=seed), cycles)


def snapshots_after_cycles(sim: Simulation, cycles: int) -> list[dict]:
    out = []
    for _ in range(cycles):
        sim.run_cycle()
        out.append(sim.snapshot())
    return out


def same(a: dict, b: dict) -> bool:
    return all(
        np.array_equal(a[k], b[k]) for k in ("species", "particle_id", "particle_centre")
    ) and (a["cycle"] == b["cycle"])


def test_one_seed_gives_identical_snapshots_over_50_cycles():
    a = run_snapshots("fig14_medium", 7, 50)
    b = run_snapshots("fig14_medium", 7, 50)
    assert all(same(x, y) for x, y in zip(a, b, strict=True))


def test_different_seeds_differ():
    a = run_snapshots("fig14_medium", 1, 3)
    b = run_snapshots("fig14_medium", 2, 3)
    assert not np.array_equal(a[0]["particle_id"], b[0]["particle_id"])
    assert not np.array_equal(a[-1]["particle_id"], b[-1]["particle_id"])


def test_set_state_continues_bit_exactly():
    sim = Simulation("fig15_large", seed=4)
    sim.run(5)
    saved = sim.get_state()
    first = snapshots_after_cycles(sim, 20)
    # on the same object
    sim.set_state(saved)
    again = snapshots_after_cycles(sim, 20)
    assert all(same(x, y) for x, y in zip(first, again, strict=True))
    # on a new simulation built with another seed
    other = Simulation("fig15_large", seed=99)
    other.set_state(saved)
    third = snapshots_after_cycles(other, 20)
    assert all(same(x, y) for x, y in zip(first, third, strict=True))
    assert third[-1]["cycle"] == 25


def test_get_state_is_a_copy():
    sim = Simulation("fig14_medium", seed=0)
    state = sim.get_state()
    sim.run_cycle()
    assert not np.array_equal(state["owner"], sim.state.owner)


@pytest.mark.parametrize(
    ("key", "value"),
    [("owner", np.zeros((3, 3), np.int32)), ("rng", np.zeros(1, np.int64))],
)
def test_set_state_rejects_a_foreign_state(key, value):
    sim = Simulation("fig14_medium", seed=0)
    state = sim.get_state()
    state[key] = value
    with pytest.raises(ValueError, match=key):
        sim.set_state(state)
    with pytest.raises(ValueError, match="missing"):
        sim.set_state({})


def test_bad_seed_is_rejected():
    with pytest.raises(ValueError, match="seed"):
        Simulation("fig14_medium", seed=-1)


@pytest.mark.parametrize(
    "lift",
    [np.zeros(3, np.int64), np.full(55, 11), np.full(55, -1), np.full(55, 1.5), ["a"] * 55],
)
def test_bad_lift_is_rejected(lift):
    sim = Simulation("fig14_medium", seed=0)
    with pytest.raises(ValueError, match="lift"):
        sim.run_cycle(lift)
