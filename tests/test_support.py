"""Support of multi-cell particles on hand-built beds: a disk rests only when held on both
sides of its centre line (docs/model.md, Support)."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import support_scenario

from seg_env import Simulation, load_scenario


def settled_disk(species: str, disk: list[int], grains: list[list[int]]) -> np.ndarray:
    """Inner (row, col) of the disk's centre after the explicit bed has settled."""
    data = support_scenario(species, len(grains), initial={"method": "explicit"})
    data["particles"][0]["positions"] = grains
    data["particles"][1]["positions"] = [disk]
    sim = Simulation(load_scenario(data), seed=1000)  # a test seed (seg_env.lab.seeds)
    return sim.state.centre[-1] - 1


FAR = [0, 20]  # a grain by the right wall, out of the way
ON_FLOOR = {"medium": 3, "large": 4}  # centre row of a disk whose bottom row is on the floor


@pytest.mark.parametrize(
    ("species", "disk", "grain", "offset"),
    [
        ("medium", [4, 10], [0, 10], "0"),  # the grain right under the centre
        ("large", [5, 10], [0, 10], "+1/2"),
        ("large", [5, 10], [0, 9], "-1/2"),
    ],
)
def test_a_disk_on_one_grain_within_half_a_cell_of_its_centre_rolls_off(
    species, disk, grain, offset
):
    row, _ = settled_disk(species, disk, [grain, FAR])
    assert row == ON_FLOOR[species], f"perched on a grain at x offset {offset}"


@pytest.mark.parametrize(
    ("species", "disk", "grains"),
    [
        ("medium", [4, 10], [[0, 9], [0, 11]]),  # grains at x offsets -1 and +1
        ("large", [5, 10], [[0, 8], [0, 11]]),  # -3/2 and +3/2
    ],
)
def test_a_disk_held_on_both_sides_stays(species, disk, grains):
    assert list(settled_disk(species, disk, grains)) == disk


@pytest.mark.parametrize(
    ("species", "disk", "grains"),
    [
        ("medium", [4, 2], [[0, 2], FAR]),  # at the left wall, a grain under its centre
        ("large", [5, 4], [[0, 3], FAR]),  # at the left wall, a grain at -1/2 (wall side)
        ("medium", [12, 2], [FAR]),  # at the left wall, nothing under it
        ("large", [12, 4], [FAR]),
    ],
)
def test_a_disk_against_a_wall_with_its_other_side_open_comes_down_the_wall(species, disk, grains):
    row, col = settled_disk(species, disk, grains)
    assert row == ON_FLOOR[species]
    assert abs(col - disk[1]) <= 2  # still by the wall


def test_a_disk_between_a_wall_and_a_grain_stays():
    # left: the wall contact below its centre line; right: a grain at +1/2
    assert list(settled_disk("large", [5, 4], [[0, 4], FAR])) == [5, 4]
