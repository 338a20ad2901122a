"""The windowed roll and the central upflow (seg_env.lab.measures.windowed_flow) on hand-built
moves: a roll that turns over inside one long window reads nothing there, and the sum of short
windows reads it."""

from __future__ import annotations

import numpy as np

from seg_env.codes import SMALL
from seg_env.lab.measures import band_displacement, windowed_flow

WIDTH = 30  # inner columns; grid columns 1..30
MIDDLE, WALL = 15, 2  # grid columns: the middle third, and within 5 columns of the left wall


def snap(positions: list[tuple[int, int]], species: list[int] | None = None) -> dict:
    grid = np.zeros((40, WIDTH + 2), np.int16)
    return {
        "species": grid,
        "particle_centre": np.array(positions, np.int64),
        "particle_species": np.array(species or [SMALL] * len(positions), np.int16),
    }


def roll_path(sign: int = 1) -> list[dict]:
    """Two grains a half-turn apart going round a loop: up the middle, across, down the wall,
    back (``sign`` -1: the other way round)."""
    lo, hi = 10, 14
    a = [(lo, MIDDLE), (hi, MIDDLE), (hi, WALL), (lo, WALL), (lo, MIDDLE)]
    b = [(hi, WALL), (lo, WALL), (lo, MIDDLE), (hi, MIDDLE), (hi, WALL)]
    if sign < 0:  # down the middle, up the wall
        a = [(hi, MIDDLE), (lo, MIDDLE), (lo, WALL), (hi, WALL), (hi, MIDDLE)]
        b = [(lo, WALL), (hi, WALL), (hi, MIDDLE), (lo, MIDDLE), (lo, WALL)]
    return [snap([pa, pb]) for pa, pb in zip(a, b, strict=True)]


def test_a_roll_that_turns_over_inside_a_long_window():
    path = roll_path()
    roll, upflow = windowed_flow(path)
    assert roll == 16.0 and upflow == 8.0  # 2 windows of +4 up the middle and -4 down a wall
    one = band_displacement(path[0], path[-1], [(10, 20), (0, 5)], by_mass=False)
    assert np.allclose(one, 0.0)  # the one long window sees no motion at all
    back, down = windowed_flow(roll_path(-1))
    assert back == -16.0 and down == -8.0


def test_only_small_grains_and_no_motion_reads_zero():
    still = [snap([(10, MIDDLE), (10, WALL)])] * 4
    assert windowed_flow(still) == (0.0, 0.0)
    rising_intruder = [snap([(10, MIDDLE), (10, WALL)], [2, SMALL]),
                       snap([(14, MIDDLE), (10, WALL)], [2, SMALL])]  # fmt: skip
    roll, upflow = windowed_flow(rising_intruder)
    assert np.isnan(roll) and np.isnan(upflow)  # no small grain in the middle: no reading
    assert all(np.isnan(v) for v in windowed_flow(still[:1]))


def test_the_flow_field_shows_the_loop_up_the_middle_and_down_the_wall():
    from seg_env.lab.claims import flow_field

    x, y, dx, dy = flow_field(roll_path(), bins=(3, 1))
    assert dy[1] == 8.0 and dy[0] == -8.0  # middle bin: two windows of +4; wall bin: -4, -4
    assert np.isnan(dy[2])  # no grain started by the right wall
    assert dx[1] == -2.0 * (MIDDLE - WALL) and dx[0] == 2.0 * (MIDDLE - WALL)  # across, twice
    _, _, _, back = flow_field(roll_path(-1), bins=(3, 1))
    assert back[1] == -8.0 and back[0] == 8.0
