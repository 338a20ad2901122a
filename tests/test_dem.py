"""The DEM reference (seg_env.lab.dem): rest, containment, the rasterised snapshot, determinism,
validation, and a measure shared with the CA. Small beds only: the file runs in seconds."""

from __future__ import annotations

import copy

import numpy as np
import pytest

pytest.importorskip("pymunk")

from seg_env import Simulation, load_scenario, metrics  # noqa: E402
from seg_env.engine.state import empty_lattice, species_r2  # noqa: E402
from seg_env.engine.templates import shape_tables  # noqa: E402
from seg_env.lab.dem import (  # noqa: E402
    DemParams,
    DemSimulation,
    intruder_diameter,
    lattice_to_mm,
    lift_mm,
    mm_to_lattice,
    rasterise,
)

BED = {
    "name": "dem_small",
    "container": {
        "width": 20,
        "height": 20,
        "headroom": 6,
        "profile": {"shape": "uniform", "amplitude": 3},
    },  # fmt: skip
    "particles": [{"species": "small", "count": 60}, {"species": "medium", "count": 1}],
    "initial": {"method": "layered", "pour_rate": 6},
    "cycles": 5,
}


def bed(seed: int = 0) -> DemSimulation:
    """A freshly poured and settled DEM bed of BED."""
    return DemSimulation(load_scenario(copy.deepcopy(BED)), seed=seed)


def check_snapshot(snap: dict, scenario) -> None:
    """The checks a CA snapshot passes (tests/helpers.py, check_invariants) on a dict."""
    ref = empty_lattice(scenario, 0)
    tables = shape_tables(species_r2(scenario))
    species, pid = snap["species"], snap["particle_id"]
    assert species.shape == ref.owner.shape and species.dtype == np.int16
    assert pid.dtype == np.int32 and snap["particle_centre"].dtype == np.int32
    walls = ref.owner == -2
    assert np.array_equal(species == -1, walls), "walls broken"
    assert np.all(pid[walls] == -1)
    n = ref.kind.shape[0]
    assert np.array_equal(snap["particle_species"], ref.kind + 1)
    counted = np.bincount(pid[pid >= 0].ravel(), minlength=n)
    for p in range(n):
        r, c = (int(v) for v in snap["particle_centre"][p])
        k = int(ref.kind[p])
        offs = tables.cells[k, r & 1, : tables.ncells[k]]
        assert np.all(pid[offs[:, 0] + r, offs[:, 1] + c] == p), f"particle {p} broken"
        assert counted[p] == tables.ncells[k], f"particle {p} has {counted[p]} cells"
    sp_of_pid = snap["particle_species"][np.maximum(pid, 0)]
    assert np.array_equal(species[pid >= 0], sp_of_pid[pid >= 0])
    assert np.all(species[(pid < 0) & ~walls] == 0)
    want = {}
    for g in scenario.particles:
        want[g.species_id] = want.get(g.species_id, 0) + g.count * g.cells
    got = dict(zip(*np.unique(species[species > 0], return_counts=True), strict=True))
    assert {int(k): int(v) for k, v in got.items()} == want


def test_scale():
    assert lift_mm(3) == pytest.approx(2.474, abs=1e-3)
    assert intruder_diameter(31) == pytest.approx(5.57, abs=0.01)
    assert intruder_diameter(55) == pytest.approx(7.42, abs=0.01)
    x, y = mm_to_lattice(*lattice_to_mm([[1, 1], [2, 5]]))
    assert np.allclose(x, [1.5, 5.0]) and np.allclose(y, [np.sqrt(3) / 2, np.sqrt(3)])


def test_bed_comes_to_rest():
    sim = bed()
    assert sim.preparation.at_rest
    assert sim.kinetic_energy() < sim.rest_energy
    stats = sim.run_cycle(3)
    assert stats.at_rest and stats.cycle == 1 and stats.steps > 0
    assert 0 < stats.hold_time < sim.params.hold_cap
    assert sim.run_cycle(0).at_rest


@pytest.mark.parametrize("params", [DemParams(), DemParams(lift="rigid", wall_friction=0.0),
                                    DemParams(mode="sine", gamma=3.0)])  # fmt: skip
def test_no_disc_leaves_the_container(params):
    sim = DemSimulation(load_scenario(copy.deepcopy(BED)), seed=1, params=params)
    for h in (3, 5, 3):
        sim.run_cycle(h)
        pos = sim.positions()
        tol = 0.25  # mm: pymunk's soft contacts overlap up to ~0.15 mm under a bed's weight
        assert np.all(pos.x - pos.radius > -tol) and np.all(pos.x + pos.radius < sim.width_mm + tol)
        assert np.all(pos.y > 0) and np.all(pos.y < sim.wall_top)  # every centre inside
        if params.mode == "tap":  # a tap ends at rest; a sine period mid-flight, where an
            # impact at 3 g with glass's restitution overlaps the floor by up to ~0.4 mm
            assert np.all(pos.y - pos.radius > -tol)
        check_snapshot(sim.snapshot(), sim.scenario)
    assert sim.box.position.y == 0.0


def test_rasterised_snapshot_passes_the_ca_checks():
    sim = bed()
    check_snapshot(sim.snapshot(), sim.scenario)
    sim.run_cycle(4)
    snap = sim.snapshot()
    check_snapshot(snap, sim.scenario)
    assert snap["cycle"] == 1
    # the bundled layered scenario, straight after its pour
    big = DemSimulation("fig15_large", seed=0, params=DemParams(pour_cap=0.05))
    check_snapshot(big.snapshot(), big.scenario)


def test_conflicts_follow_the_documented_assignment():
    scenario = load_scenario({
        "name": "conflict",
        "container": {"width": 20, "height": 12, "headroom": 3},
        "particles": [{"species": "small", "count": 4}, {"species": "medium", "count": 1}],
    })  # fmt: skip
    (mx,), (my,) = lattice_to_mm([[5, 10]])  # the intruder's centre on a lattice site
    (sx,), (sy,) = lattice_to_mm([[1, 4]])  # a site on the floor row
    x = np.array([sx, sx, mx, 3.0, mx])
    y = np.array([sy + 0.01, sy, my, 100.0, my])  # disc 1 is the lower of the two at (1, 4)
    snap = rasterise(scenario, x, y)
    check_snapshot(snap, scenario)
    centre = snap["particle_centre"]
    assert tuple(centre[4]) == (5, 10)  # intruders first: it keeps its own site
    assert tuple(centre[1]) == (1, 4)  # the lower small disc gets the contested cell
    assert tuple(centre[0]) in {(2, 4), (2, 5)}  # the other: a nearest free cell, a row up
    # the small disc on the intruder's centre goes to the nearest cell outside its disk
    xl, yl = mm_to_lattice(mx, my)
    r, c = centre[2]
    d2 = (c + 0.5 * (r & 1) - xl) ** 2 + (r * np.sqrt(3) / 2 - yl) ** 2
    assert snap["particle_id"][r, c] == 2 and d2 == pytest.approx(9.0)  # r^2 = 9: first ring
    assert centre[3][0] == snap["species"].shape[0] - 2  # far above: the top headroom row
    # an intruder pressed into the corner takes the nearest site where its disk fits
    snap = rasterise(scenario, np.array([sx, sx, sx, sx, 0.0]), np.array([9.0, 8, 7, 6, 0]))
    check_snapshot(snap, scenario)
    tables = shape_tables(species_r2(scenario))
    h, w = snap["species"].shape
    xl, yl = mm_to_lattice(0.0, 0.0)
    best = []
    for r in range(h):
        for c in range(w):
            offs = tables.cells[1, r & 1, : tables.ncells[1]]
            rows, cols = offs[:, 0] + r, offs[:, 1] + c
            if rows.min() >= 1 and rows.max() <= h - 2 and cols.min() >= 1 and cols.max() <= w - 2:
                best.append(((c + 0.5 * (r & 1) - xl) ** 2 + (r * np.sqrt(3) / 2 - yl) ** 2, r, c))
    assert tuple(snap["particle_centre"][4]) == min(best)[1:]


def test_seeded_runs_repeat_exactly():
    a, b = bed(3), bed(3)
    for sim in (a, b):
        sim.run_cycle(3)
        sim.run_cycle(2.5)
    pa, pb = a.positions(), b.positions()
    assert np.array_equal(pa.x, pb.x) and np.array_equal(pa.y, pb.y)
    assert a.steps == b.steps
    c = bed(4)
    c.run_cycle(3)
    assert not np.array_equal(c.positions().x, pa.x)


def test_bad_values_name_their_field():
    with pytest.raises(ValueError, match=r"dem\.grain_friction: got -0\.1, expected a number"):
        DemParams(grain_friction=-0.1)
    with pytest.raises(ValueError, match=r"dem\.dt: got 0"):
        DemParams(dt=0)
    with pytest.raises(ValueError, match=r"dem\.wall_friction: got -1"):
        DemSimulation(BED, wall_friction=-1)
    with pytest.raises(ValueError, match=r"dem\.withdraw_accel: got 0\.5"):
        DemParams(withdraw_accel=0.5)
    with pytest.raises(ValueError, match=r"dem\.mode: got 'shake'"):
        DemParams(mode="shake")
    full = {  # fits the lattice (390 of 400 cells) but not as discs at a packing of 0.8
        "container": {
            "width": 20,
            "height": 20,
            "headroom": 1,
            "profile": {"shape": "uniform", "amplitude": 0},
        },  # fmt: skip
        "particles": [{"species": "small", "count": 390}],
    }
    with pytest.raises(ValueError, match=r"container: got .* mm .*expected room for"):
        DemSimulation(full)
    with pytest.raises(ValueError, match=r"h: got -1"):
        bed().run_cycle(-1)


def test_a_measure_agrees_on_the_same_hand_built_bed():
    scenario = load_scenario(copy.deepcopy(BED))
    ca = Simulation(scenario, seed=5)
    ca.run_cycle()
    ca_snap = ca.snapshot()
    dem = bed()
    dem.set_positions(*lattice_to_mm(ca_snap["particle_centre"]))  # discs on the CA's sites
    dem_snap = dem.snapshot()
    check_snapshot(dem_snap, scenario)
    for key in ("species", "particle_id", "particle_species", "particle_centre"):
        assert np.array_equal(dem_snap[key], ca_snap[key]), key
    assert np.array_equal(metrics.surface_height(dem_snap), metrics.surface_height(ca_snap))
    assert np.array_equal(
        metrics.intruders_at_surface(dem_snap), metrics.intruders_at_surface(ca_snap)
    )


def test_an_explicit_bed_starts_on_its_lattice_sites():
    ca = Simulation(load_scenario(copy.deepcopy(BED)), seed=2).snapshot()
    inner = (ca["particle_centre"] - 1).tolist()
    data = copy.deepcopy(BED)
    data["initial"] = {"method": "explicit"}
    data["particles"] = [
        {"species": "small", "positions": inner[:60]},
        {"species": "medium", "positions": inner[60:]},
    ]
    sim = DemSimulation(data)
    assert sim.preparation.at_rest
    check_snapshot(sim.snapshot(), sim.scenario)
