"""Measures on hand-made beds whose answers are known."""

import numpy as np
import pytest

from seg_env import Simulation, metrics
from seg_env.lab import measures


def bed(species_rows: list[str]) -> dict:
    """A snapshot from text rows, top row first: '.' void, 's' small, 'A'/'B' intruders.

    Each intruder letter is one particle; walls are added around.
    """
    rows = species_rows[::-1]
    h, w = len(rows) + 1, len(rows[0])
    species = np.full((h + 2, w + 2), -1, np.int16)
    pid = np.full((h + 2, w + 2), -1, np.int32)
    species[1:-1, 1:-1] = 0
    kinds, centres, next_id, letters = [], [], 0, {}
    for r, line in enumerate(rows):
        for c, ch in enumerate(line):
            if ch == ".":
                continue
            if ch == "s":
                ident, kind = next_id, 1
                next_id += 1
                kinds.append(1)
                centres.append((r + 1, c + 1))
            else:
                if ch not in letters:
                    letters[ch] = next_id
                    next_id += 1
                    kinds.append(2)
                    centres.append((r + 1, c + 1))
                ident, kind = letters[ch], 2
            species[r + 1, c + 1] = kind
            pid[r + 1, c + 1] = ident
    return {
        "species": species,
        "particle_id": pid,
        "particle_species": np.array(kinds, np.int32),
        "particle_centre": np.array(centres, np.int32),
        "cycle": 0,
    }


TOP = bed(["AA..BB", "AAssBB", "ssssss", "ssssss"])
BOTTOM = bed(["ssssss", "ssssss", "AAssBB", "AAssBB"])


def test_surface_height_and_owner():
    assert metrics.surface_height(TOP).tolist() == [4, 4, 3, 3, 4, 4]
    owners = metrics.surface_owner(TOP)
    assert owners[0] == owners[1] and owners[4] == owners[5] and owners[0] != owners[4]
    assert metrics.intruders_at_surface(TOP).tolist() == [True, True]
    assert metrics.intruders_at_surface(BOTTOM).tolist() == [False, False]


def test_segregation_index_sign():
    assert metrics.segregation_index(TOP) > 0.3
    assert metrics.segregation_index(BOTTOM) < -0.3


def test_mixing_indices_tell_segregated_from_mixed():
    segregated = bed(["AAAAAA", "AAAAAA", "ssssss", "ssssss"])
    mixed = bed(["AsAsAs", "sAsAsA", "AsAsAs", "sAsAsA"])
    assert metrics.rose_index(segregated, bin_size=2) == pytest.approx(0.0)
    assert metrics.rose_index(mixed, bin_size=2) == pytest.approx(1.0)
    assert metrics.lacey_index(mixed, bin_size=2) > metrics.lacey_index(segregated, bin_size=2)


def test_packing_fraction_counts_below_the_top_two_rows():
    dense = bed(["ssss", "ssss", "ssss", "ssss"])
    holey = bed(["ssss", "ssss", "s.s.", "ssss"])
    assert metrics.packing_fraction(dense) == pytest.approx(1.0)
    assert metrics.packing_fraction(holey) == pytest.approx(6 / 8)


def test_first_and_all():
    rows = [[False, False], [True, False], [True, False], [True, True]]
    assert metrics.first_and_all(rows) == (1, 3)
    assert metrics.first_and_all(rows[:3]) == (1, None)


def test_metrics_on_a_simulated_bed():
    sim = Simulation("fig14_medium", seed=0)
    snap = sim.snapshot()
    assert metrics.segregation_index(snap) < 0  # intruders start on the floor
    assert not metrics.intruders_at_surface(snap).any()
    assert metrics.intruder_diameter(snap) == 6
    assert 0.8 < metrics.packing_fraction(snap) <= 1.0
    assert 14 <= metrics.bed_height(snap) <= 20  # 924 cells over 55 columns, loosely packed


def moved(before: dict, moves: dict[int, tuple[int, int]]) -> dict:
    """A copy of a snapshot whose particles ``moves`` maps to new grid centres (the grid is
    not redrawn: band_displacement reads the centres, and the cells from ``before``)."""
    after = {k: np.array(v, copy=True) if isinstance(v, np.ndarray) else v
             for k, v in before.items()}  # fmt: skip
    for p, centre in moves.items():
        after["particle_centre"][p] = centre
    return after


def test_band_displacement_of_hand_made_moves():
    # grid rows 1-2: s A A s (A: one 4-cell intruder, centre in inner column 1); row 3: s s s s
    snap = bed(["ssss", "sAAs", "sAAs"])
    centre = snap["particle_centre"]
    ids = {tuple(c): p for p, c in enumerate(centre.tolist())}
    intruder = int(metrics.intruder_ids(snap)[0])
    # the three grains of inner column 0 rise 3 rows: that band moves 3, the others nothing
    left = [ids[(1, 1)], ids[(2, 1)], ids[(3, 1)]]
    after = moved(snap, {p: (centre[p, 0] + 3, 1) for p in left})
    assert measures.band_displacement(snap, after, [(0, 1), (1, 3), (3, 4)]).tolist() == [
        3.0, 0.0, 0.0
    ]  # fmt: skip
    # band (1, 3): the intruder rises 1 row, the grains above it (grid (3, 2), (3, 3)) sink 2:
    # no mass moves, (4 * 1 - 2 - 2) / 6 = 0, though the particles' mean is (1 - 4) / 3 = -1
    moves = {intruder: (centre[intruder, 0] + 1, centre[intruder, 1])}
    moves |= {ids[(3, 2)]: (1, 2), ids[(3, 3)]: (1, 3)}
    after = moved(snap, moves)
    assert measures.band_displacement(snap, after, [(1, 3)])[0] == pytest.approx(0.0)
    assert measures.band_displacement(snap, after, [(1, 3)], by_mass=False)[0] == pytest.approx(-1)
    assert np.isnan(measures.band_displacement(snap, snap, [(4, 5)])[0])  # an empty band
    with pytest.raises(ValueError, match="bands"):
        measures.band_displacement(snap, snap, [(2, 2)])


def test_near_walls_counts_surface_intruders_up_to_one_width_from_a_wall():
    buried = Simulation("fig15_large", seed=1000).snapshot()  # layered: intruders on the floor
    assert not metrics.intruders_at_surface(buried).any()
    assert measures.near_walls(buried) == 0.0  # buried by a wall: not counted

    def bed(positions):  # large disks (8 columns wide) resting on the floor, nothing on top
        return Simulation({"name": "walls", "cycles": 0, "initial": {"method": "explicit"},
                           "container": {"width": 40, "height": 20, "headroom": 10,
                                         "profile": {"shape": "uniform", "amplitude": 0}},
                           "particles": [{"species": "large", "count": len(positions),
                                          "positions": positions}]}, seed=0).snapshot()  # fmt: skip

    # touching the wall, and a second one touching it (8 columns of bed between it and the
    # wall): both near; a third in the middle is not
    assert measures.near_walls(bed([[4, 3], [4, 11], [4, 26]])) == pytest.approx(2 / 3)
    # the second one column further out: 9 columns between it and the wall
    assert measures.near_walls(bed([[4, 3], [4, 12], [4, 26]])) == pytest.approx(1 / 3)
