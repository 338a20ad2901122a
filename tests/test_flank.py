"""Flank angles of hand-built surfaces whose slopes are known."""

import math

import numpy as np
import pytest

from seg_env import metrics
from seg_env.lab.measures import flank_angles, flank_angles_of_surface

SIXTY = math.degrees(math.atan(2 * math.sqrt(3) / 2))  # 2 rows per column: 60.0
ONE_PER_COLUMN = math.degrees(math.atan(math.sqrt(3) / 2))  # 1 row per column: 40.89
HALF_PER_COLUMN = math.degrees(math.atan(math.sqrt(3) / 4))  # 1 row per 2 columns: 23.41


def heap(left_rise: list[float], right_fall: list[float], top: int = 1) -> list[float]:
    """A surface that climbs through ``left_rise``, holds its last height for ``top`` columns,
    then descends through ``right_fall``."""
    return list(left_rise) + [left_rise[-1]] * (top - 1) + list(right_fall)


def snapshot_of(surface: list[int], headroom: int = 2) -> dict:
    """A snapshot whose column ``c`` is filled with small particles up to ``surface[c]`` rows,
    one particle per cell, walls (-1) around (floor, sides and lid)."""
    width, height = len(surface), max(surface) + headroom
    species = np.full((height + 2, width + 2), -1, np.int16)
    pid = np.full((height + 2, width + 2), -1, np.int32)
    species[1:-1, 1:-1] = 0
    centres = []
    for c, z in enumerate(surface):
        for r in range(z):
            species[r + 1, c + 1] = 1
            pid[r + 1, c + 1] = len(centres)
            centres.append((r + 1, c + 1))
    return {
        "species": species,
        "particle_id": pid,
        "particle_species": np.ones(len(centres), np.int32),
        "particle_centre": np.array(centres, np.int32).reshape(-1, 2),
        "cycle": 0,
    }


TRIANGLE = heap(list(range(0, 11, 2)), list(range(8, -1, -2)))  # 0 2 .. 10 .. 2 0


def test_constants_are_the_known_angles():
    assert SIXTY == pytest.approx(60.0, abs=1e-9)
    assert ONE_PER_COLUMN == pytest.approx(40.89, abs=0.01)
    assert HALF_PER_COLUMN == pytest.approx(23.41, abs=0.01)


def test_symmetric_triangle_heap_is_sixty_degrees():
    left, right = flank_angles_of_surface(TRIANGLE)
    assert left == pytest.approx(60.0, abs=0.5)
    assert right == pytest.approx(60.0, abs=0.5)
    assert left == pytest.approx(SIXTY, abs=1e-9)
    assert right == pytest.approx(SIXTY, abs=1e-9)


def test_asymmetric_heap_gives_each_flank_its_slope():
    # left: 2 rows per column; right: 1 row per column
    surface = heap(list(range(0, 11, 2)), list(range(9, -1, -1)))
    left, right = flank_angles_of_surface(surface)
    assert left == pytest.approx(SIXTY, abs=1e-6)
    assert right == pytest.approx(ONE_PER_COLUMN, abs=1e-6)
    # mirrored, the angles swap
    left_m, right_m = flank_angles_of_surface(surface[::-1])
    assert (left_m, right_m) == pytest.approx((right, left), abs=1e-9)


def test_half_row_per_column_staircase_is_about_23_degrees():
    up = [k // 2 for k in range(21)]  # 0 0 1 1 2 2 .. 10: one row per two columns
    left, right = flank_angles_of_surface(up + up[::-1][1:])
    assert left == pytest.approx(HALF_PER_COLUMN, abs=0.5)
    assert right == pytest.approx(HALF_PER_COLUMN, abs=0.5)
    # an exact half-row slope in float heights gives the angle itself
    ramp = [k / 2 for k in range(21)]
    left, right = flank_angles_of_surface(ramp + ramp[::-1][1:])
    assert (left, right) == pytest.approx((HALF_PER_COLUMN, HALF_PER_COLUMN), abs=1e-9)


def test_floor_and_plateau_belong_to_no_flank():
    # a flat floor either side and a 3-column flat top change nothing
    surface = [0, 0, 0] + heap(list(range(0, 11, 2)), list(range(8, -1, -2)), top=3) + [0] * 4
    assert flank_angles_of_surface(surface) == pytest.approx((SIXTY, SIXTY), abs=1e-9)
    # with the band's full range the floor's last point and the plateau's edge are used,
    # but not the floor beyond it nor the plateau's inside
    assert flank_angles_of_surface(surface, 0.0, 1.0) == pytest.approx((SIXTY, SIXTY), abs=1e-9)


def test_heights_are_taken_above_the_lowest_surface():
    raised = [z + 7 for z in TRIANGLE]
    assert flank_angles_of_surface(raised) == pytest.approx((SIXTY, SIXTY), abs=1e-9)


def test_band_selects_the_part_of_the_flank_that_is_fitted():
    # left flank: 1 row per column up to 4 rows, then 2 rows per column up to the peak at 12
    left_rise = [0, 1, 2, 3, 4, 6, 8, 10, 12]
    surface = heap(left_rise, [10, 8, 6, 4, 2, 0])
    left_low, _ = flank_angles_of_surface(surface, 0.0, 4 / 12)
    left_high, right = flank_angles_of_surface(surface, 4 / 12, 1.0)
    assert left_low == pytest.approx(ONE_PER_COLUMN, abs=1e-6)
    assert left_high == pytest.approx(SIXTY, abs=1e-6)
    assert right == pytest.approx(SIXTY, abs=1e-6)
    left_all, _ = flank_angles_of_surface(surface)
    assert ONE_PER_COLUMN + 1.0 < left_all < SIXTY - 1.0


def test_flat_bed_is_nan():
    left, right = flank_angles_of_surface([5] * 12)
    assert math.isnan(left) and math.isnan(right)
    left, right = flank_angles(snapshot_of([3] * 8))
    assert math.isnan(left) and math.isnan(right)


def test_flank_with_fewer_than_two_band_points_is_nan():
    # peak against the left wall: nothing left of it
    left, right = flank_angles_of_surface(list(range(10, -1, -2)))
    assert math.isnan(left)
    assert right == pytest.approx(SIXTY, abs=1e-9)
    # a one-step left flank has a single point in the 20-80 % band
    left, right = flank_angles_of_surface([0, 5, 10, 8, 6, 4, 2, 0])
    assert math.isnan(left)
    assert right == pytest.approx(SIXTY, abs=1e-9)


def test_a_flank_falling_toward_the_peak_is_negative():
    # in the 20-80 % band (2..8 rows) the left flank reads 8 8 2 2: falling toward the peak
    surface = [0, 8, 8, 2, 2, 10, 8, 6, 4, 2, 0]
    left, right = flank_angles_of_surface(surface)
    slope_rows = -12 / 5  # least squares through (1, 8) (2, 8) (3, 2) (4, 2)
    assert left == pytest.approx(math.degrees(math.atan(slope_rows * math.sqrt(3) / 2)), abs=1e-9)
    assert left == pytest.approx(-64.3, abs=0.1)
    assert right == pytest.approx(SIXTY, abs=1e-9)


def test_equal_peaks_pick_the_longest_then_the_central_plateau():
    # two single-column peaks of 10: the one nearer the middle is the peak
    surface = [0, 5, 10, 5, 0, 2, 4, 6, 8, 10, 8, 6, 4, 2, 0]
    left, right = flank_angles_of_surface(surface)
    assert left == pytest.approx(SIXTY, abs=1e-9)
    assert right == pytest.approx(SIXTY, abs=1e-9)
    # a wider top wins over a central one
    surface = [0, 2, 4, 6, 8, 10, 10, 8, 6, 4, 2, 0, 5, 10, 5, 0, 0, 0, 0, 0, 0]
    assert flank_angles_of_surface(surface) == pytest.approx((SIXTY, SIXTY), abs=1e-9)


def test_snapshot_gives_the_same_as_its_surface():
    surface = heap(list(range(0, 11, 2)), list(range(9, -1, -1)))
    snap = snapshot_of(surface)
    assert metrics.surface_height(snap).tolist() == surface
    assert flank_angles(snap) == flank_angles_of_surface(surface)
    assert flank_angles(snap) == pytest.approx((SIXTY, ONE_PER_COLUMN), abs=1e-6)
    assert flank_angles(snap, 0.1, 0.9) == flank_angles_of_surface(surface, 0.1, 0.9)
    # empty columns count as height 0
    snap = snapshot_of([0, 0] + TRIANGLE + [0])
    assert flank_angles(snap) == pytest.approx((SIXTY, SIXTY), abs=1e-9)


@pytest.mark.parametrize(
    ("low", "high"),
    [(-0.1, 0.8), (0.2, 1.1), (0.5, 0.5), (0.8, 0.2), (float("nan"), 0.8), (0.2, "high")],
)
def test_bad_band_is_a_value_error_naming_it(low, high):
    with pytest.raises(ValueError, match=r"low, high: got low=.*expected .*0 <= low < high <= 1"):
        flank_angles_of_surface(TRIANGLE, low, high)
    with pytest.raises(ValueError, match="low, high"):
        flank_angles(snapshot_of(TRIANGLE), low, high)


@pytest.mark.parametrize("surface", [[], [[1, 2], [3, 4]], [0, 1, float("nan"), 1, 0]])
def test_bad_surface_is_a_value_error_naming_it(surface):
    with pytest.raises(ValueError, match="surface: got .*expected"):
        flank_angles_of_surface(surface)


def test_band_bounds_are_inclusive():
    # z = 2 and z = 8 lie exactly on the 20 % and 80 % bounds of a peak of 10
    surface = [0, 2, 8, 10, 8, 2, 0]
    left, right = flank_angles_of_surface(surface)
    slope = 6 * math.sqrt(3) / 2
    assert left == pytest.approx(math.degrees(math.atan(slope)), abs=1e-9)
    assert right == pytest.approx(left, abs=1e-9)
