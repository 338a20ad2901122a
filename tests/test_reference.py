"""The numba kernels agree, draw for draw, with the slow pure-Python reference."""

import numpy as np
import pytest
from helpers import SMALL_MIXED, kernel_lift, support_scenario

from seg_env import Simulation, codes, load_scenario
from seg_env.engine.reference import ReferenceLattice
from seg_env.engine.state import STATE_FIELDS, settle, species_r2


def kernel_substep(sim: Simulation) -> None:
    settle(sim.state, sim._work, sim.scenario.dynamics, 1, 1)


def reference_of(sim: Simulation) -> ReferenceLattice:
    return reference_of_state(sim.state, sim.scenario)


def reference_of_state(state, sc) -> ReferenceLattice:
    d = sc.dynamics
    return ReferenceLattice(state, species_r2(sc), d.restitution, d.friction, d.max_speed,
                            d.angle_of_repose, d.intruder_lag)  # fmt: skip


def lift_both(sim: Simulation, rng: np.random.Generator, cycle: int) -> ReferenceLattice:
    """A random lift applied to the kernel state and to a reference built from it."""
    lift = rng.integers(0, sim.scenario.container.headroom + 1, sim.width).astype(np.int64)
    ref = reference_of(sim)
    ref.lift(lift)
    kernel_lift(sim, lift)
    return ref


def assert_same(sim: Simulation, ref: ReferenceLattice, when: str) -> None:
    mine = sim.state
    theirs = ref.to_state()
    for key in STATE_FIELDS:
        assert np.array_equal(getattr(mine, key), getattr(theirs, key)), f"{key} differs {when}"


def scenario(width: int, small: int, friction: float, restitution: float) -> dict:
    dynamics = {"friction": friction, "restitution": restitution, "fall": "synchronous"}
    data = {**SMALL_MIXED, "dynamics": dynamics}
    data["container"] = {**SMALL_MIXED["container"], "width": width}
    data["particles"] = [dict(g) for g in SMALL_MIXED["particles"]]
    data["particles"][0]["count"] = small
    return data


@pytest.mark.parametrize(
    ("seed", "width", "small", "friction", "restitution"),
    [
        (1000, 22, 150, 0.2, 0.5),
        (1001, 16, 90, 0.0, 0.9),
        (1002, 22, 120, 0.5, 1.0),
        (1003, 18, 60, 0.1, 0.7),
    ],  # test seeds (seg_env.lab.seeds)
)
def test_kernels_match_the_reference_step_by_step(seed, width, small, friction, restitution):
    sim = Simulation(load_scenario(scenario(width, small, friction, restitution)), seed=seed)
    rng = np.random.default_rng(seed)
    checked_collisions = 0
    for cycle in range(4):
        ref = lift_both(sim, rng, cycle)
        assert_same(sim, ref, f"after the lift of cycle {cycle}")
        for k in range(200):
            before = sim.state.speed.copy()
            ref.substep()
            kernel_substep(sim)
            assert_same(sim, ref, f"after sub-step {k} of cycle {cycle}")
            checked_collisions += int(np.sum((sim.state.speed > 0) & (sim.state.speed < before)))
            if np.all(sim.state.vdir == codes.REST):
                break
    assert checked_collisions > 0, "the comparison must cover rebounds"


@pytest.mark.parametrize(
    ("seed", "fall"),
    [
        (1009, {"fall": "synchronous"}),
        (1009, {"fall": "rigid"}),
        (1004, {"fall": "rigid"}),
        (1004, {"fall": "lowest_first"}),
        (1005, {"fall": "synchronous_drop"}),
        (1004, {"fall": "unzip"}),
    ],
)
def test_full_settle_equals_settling_one_sub_step_at_a_time(seed, fall):
    """The awake flags only skip work: a whole-cycle settle (which keeps them between
    sub-steps) gives exactly what sub-steps with everything awake give."""
    data = scenario(22, 150, 0.2, 0.5)
    data["dynamics"].update(fall)
    whole = Simulation(load_scenario(data), seed=seed)
    stepwise = Simulation(load_scenario(data), seed=seed)
    rng = np.random.default_rng(seed)
    for _ in range(6):
        lift = rng.integers(0, 7, whole.width).astype(np.int64)
        for sim in (whole, stepwise):
            kernel_lift(sim, lift)
        dyn = whole.scenario.dynamics
        settle(whole.state, whole._work, dyn, 10**6, dyn.max_substeps)
        for _ in range(dyn.max_substeps):  # everything awake at every sub-step
            if settle(stepwise.state, stepwise._work, dyn, 1, 1)[2]:
                break
        for key in STATE_FIELDS:
            assert np.array_equal(getattr(whole.state, key), getattr(stepwise.state, key)), key


@pytest.mark.parametrize(
    ("seed", "fall"),
    [(1000, "rigid"), (1001, "rigid"), (1002, "rigid"), (1000, "lowest_first"),
     (1001, "lowest_first"), (1000, "synchronous_drop"), (1001, "synchronous_drop"),
     (1002, "synchronous_drop"), (1000, "unzip"), (1001, "unzip"), (1002, "unzip")],
)  # fmt: skip
def test_the_other_falls_match_the_reference(seed, fall):
    """The rigid fall, its exact order, its unzipped start and the synchronous update with
    drops (the paper's own update is checked above, with its collisions)."""
    step_both(seed, {"fall": fall}, substeps=200)


def step_both(seed: int, dynamics: dict, substeps: int, check: bool = True) -> Simulation:
    """Three random lifts of the small mixed bed under ``dynamics``, each settled sub-step by
    sub-step in the kernel and the reference, compared after every sub-step when ``check``;
    returns the kernel's simulation. Fails if a cycle has not come to rest within
    ``substeps``."""
    data = scenario(18, 110, 0.2, 0.5)
    data["dynamics"].update(dynamics)
    sim = Simulation(load_scenario(data), seed=seed)
    rng = np.random.default_rng(seed)
    for cycle in range(3):
        ref = lift_both(sim, rng, cycle)
        at_rest = False
        for k in range(substeps):
            active, _ = ref.step(dynamics["fall"])
            at_rest = settle(sim.state, sim._work, sim.scenario.dynamics, 1, 1)[2]
            if check:
                assert_same(sim, ref, f"after sub-step {k} of cycle {cycle}")
                assert at_rest == (active == 0)
            if at_rest:
                break
        assert at_rest, f"cycle {cycle} did not come to rest"
    return sim


@pytest.mark.parametrize(
    ("seed", "fall", "lag"),
    [(1000, "rigid", 0.3), (1001, "rigid", 0.7), (1002, "lowest_first", 0.5),
     (1003, "unzip", 0.5)],
)  # fmt: skip
def test_the_intruder_lag_matches_the_reference(seed, fall, lag):
    """A falling intruder that lags a sub-step (``dynamics.intruder_lag``) draws and holds
    alike in the kernel and the reference, a lagging bed still comes to rest, and the lag
    acts (the same lifts without it end elsewhere)."""
    lagging = step_both(seed, {"fall": fall, "intruder_lag": lag}, substeps=400)
    plain = step_both(seed, {"fall": fall, "intruder_lag": 0.0}, substeps=400, check=False)
    assert not np.array_equal(lagging.state.centre, plain.state.centre)


@pytest.mark.parametrize(
    "fall", ["rigid", "synchronous", "lowest_first", "synchronous_drop", "unzip"]
)
@pytest.mark.parametrize(
    ("species", "disk", "grains"),
    [
        ("medium", (4, 10), [(0, 10)]),  # a grain under its centre: rolls (either side)
        ("large", (5, 10), [(0, 10)]),  # a grain at +1/2: rolls West
        ("medium", (4, 2), [(0, 2)]),  # by the wall, on a grain under its centre
        ("large", (12, 4), []),  # by the wall, nothing under it: comes down the wall
        ("medium", (4, 10), [(0, 9), (0, 11)]),  # held on both sides
        ("medium", (14, 10), []),  # nothing under it, away from the walls: falls free
    ],
)
def test_the_support_rule_matches_the_reference(fall, species, disk, grains):
    """Hand-built beds of the support rule of disks, from placement to rest, sub-step by
    sub-step: rolls, drops and slides down a wall, in both falls."""
    from seg_env.engine.state import Workspace, empty_lattice, place

    data = support_scenario(species, len(grains) + 1, initial={"method": "pour"},
                            dynamics={"fall": fall})  # fmt: skip
    sc = load_scenario(data)
    state = empty_lattice(sc, seed=1005)
    work = Workspace(sc, state)
    for p, (row, col) in enumerate([*grains, (0, 20)]):
        place(state, work.tables, p, row + 1, col + 1, "grain")
    place(state, work.tables, len(grains) + 1, disk[0] + 1, disk[1] + 1, "disk")
    ref = reference_of_state(state, sc)
    for k in range(300):
        at_rest = settle(state, work, sc.dynamics, 1, 1)[2]
        ref.step(fall)
        theirs = ref.to_state()
        for key in STATE_FIELDS:
            assert np.array_equal(getattr(state, key), getattr(theirs, key)), f"{key}, {k}"
        if at_rest:
            break
    assert at_rest


def test_synchronous_drop_drops_a_free_disk_and_a_free_grain_straight_down():
    """A disk and a grain falling free take the drop of two rows at every sub-step (column
    unchanged) in ``synchronous_drop``; in the paper's update they step one row (SW or SE)."""
    from seg_env.engine.state import Workspace, empty_lattice, place

    for fall, rows in (("synchronous_drop", 2), ("synchronous", 1)):
        data = support_scenario("medium", 1, initial={"method": "pour"}, dynamics={"fall": fall})
        sc = load_scenario(data)
        state = empty_lattice(sc, seed=1007)
        work = Workspace(sc, state)
        place(state, work.tables, 0, 16, 4, "grain")
        place(state, work.tables, 1, 16, 14, "disk")
        start = state.centre.copy()
        for _ in range(4):
            settle(state, work, sc.dynamics, 1, 1)
        assert list(start[:, 0] - state.centre[:, 0]) == [4 * rows, 4 * rows], fall
        if fall == "synchronous_drop":  # straight down: the columns stay
            assert np.array_equal(state.centre[:, 1], start[:, 1])


@pytest.mark.parametrize("fall", ["rigid", "synchronous", "synchronous_drop", "unzip"])
def test_the_pour_matches_the_reference(fall):
    """The pour from either row parity, placed and fallen, draw for draw."""
    from seg_env.engine.args import kernel_args
    from seg_env.engine.pour import pour
    from seg_env.engine.state import Workspace, empty_lattice

    data = scenario(16, 60, 0.2, 0.5)
    data["dynamics"]["fall"] = fall
    sc = load_scenario(data)
    state = empty_lattice(sc, seed=1006)
    work = Workspace(sc, state)
    ref = reference_of_state(state, sc)
    queue = np.arange(state.kind.shape[0], dtype=np.int32)[::-1].copy()  # intruders first
    top_row = state.owner.shape[0] - 2
    source = sc.initial.source_columns(sc.container.width)
    got = pour(queue, 3, top_row, sc.container.width, source, 5000,
               *kernel_args(state, work, work.tables, sc.dynamics))  # fmt: skip
    want = ref.pour([int(p) for p in queue], 3, top_row, sc.container.width, source, 5000,
                    fall)  # fmt: skip
    assert (int(got[0]), int(got[1])) == want and want[1] == queue.shape[0]
    theirs = ref.to_state()
    for key in STATE_FIELDS:
        assert np.array_equal(getattr(state, key), getattr(theirs, key)), key


@pytest.mark.parametrize("fall", ["rigid", "synchronous"])
@pytest.mark.parametrize("angle", [24.0, 12.0])
def test_surface_flow_matches_the_reference(fall, angle):
    """A cone poured at the lattice's own 60 degrees (flow off), with a medium disk dropped on
    it, slumps under the flow rule: kernels and reference agree at every sub-step, and the
    grains do roll."""
    data = {
        "name": "steep_cone",
        "container": {"width": 40, "height": 30, "headroom": 4,
                      "profile": {"shape": "uniform", "amplitude": 0}},
        "particles": [{"species": "small", "count": 260}, {"species": "medium", "count": 1}],
        "initial": {"method": "pour", "pour_rate": 1, "pour_width": 1},
        "dynamics": {"fall": fall, "angle_of_repose": 60.0},
    }  # fmt: skip
    sim = Simulation(load_scenario(data), seed=1007)
    data["dynamics"]["angle_of_repose"] = angle
    flowing = Simulation(load_scenario(data), seed=1007)  # its own workspace and angle
    flowing.set_state(sim.get_state())
    ref = reference_of(flowing)
    start = flowing.state.centre.copy()
    for k in range(2000):
        active, _ = ref.substep_rigid() if fall == "rigid" else ref.substep()
        at_rest = settle(flowing.state, flowing._work, flowing.scenario.dynamics, 1, 1)[2]
        assert_same(flowing, ref, f"after sub-step {k}")
        if at_rest:
            break
    assert at_rest
    moved = np.any(flowing.state.centre != start, axis=1)
    assert moved.sum() >= 20, f"grains must flow: {moved.sum()} moved"


@pytest.mark.parametrize("lift", [2, 3])
def test_a_lift_into_the_lid_is_cut_back_alike(lift):
    """A container filled to its inner height: the top rows' lifts are cut back by the lid
    (an odd lift rounds to one row more than the headroom half the time), and the rows under
    them, blocked by particles already lifted, are cut back in turn, alike in both."""
    data = {"name": "full", "container": {"width": 8, "height": 6, "headroom": 3,
                                          "profile": {"shape": "uniform", "amplitude": 0}},
            "particles": [{"species": "small", "count": 48,
                           "positions": [[r, c] for r in range(6) for c in range(8)]}],
            "initial": {"method": "explicit"}}  # fmt: skip
    for seed in (1000, 1001, 1002):
        sim = Simulation(load_scenario(data), seed=seed)
        ref = reference_of(sim)
        before = sim.state.centre[:, 0].copy()
        rows = np.full(sim.width, lift, np.int64)
        ref.lift(rows)
        kernel_lift(sim, rows)
        state = ref.to_state()
        for field in STATE_FIELDS:
            assert np.array_equal(getattr(state, field), getattr(sim.state, field)), field
        assert sim.state.centre[:, 0].max() < sim.state.owner.shape[0] - 1  # under the lid
        assert np.all(sim.state.centre[:, 0] >= before)
        assert (sim.state.owner >= 0).sum() == 48  # one cell each, none lost or doubled


@pytest.mark.parametrize("fall", ["rigid", "unzip"])
def test_unzip_starts_a_lifted_bed_from_the_bottom_up(fall):
    """A crystal lifted 4 rows: in ``rigid`` the whole bed falls in the first sub-step; in
    ``unzip`` only its bottom row does (the rows above wait for the cells under them to be
    left), and one more row in the next sub-step."""
    sim = Simulation(load_scenario("pile_small").with_dynamics(fall=fall), seed=1003)
    kernel_lift(sim, np.full(sim.width, 4, np.int64))
    lifted = sim.state.centre.copy()
    kernel_substep(sim)
    moved = np.flatnonzero((sim.state.centre != lifted).any(axis=1))
    bottom = lifted[:, 0] == lifted[:, 0].min()
    if fall == "rigid":
        assert moved.size == len(lifted)
    else:
        assert set(moved) == set(np.flatnonzero(bottom))
        kernel_substep(sim)
        moved = np.flatnonzero((sim.state.centre != lifted).any(axis=1))
        assert set(moved) == set(np.flatnonzero(lifted[:, 0] <= lifted[:, 0].min() + 1))
