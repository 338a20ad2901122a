"""Measures on hand-made beds whose answers are known."""

import numpy as np
import pytest

from seg_env import Simulation, metrics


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
