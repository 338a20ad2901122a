import numpy as np
import pytest

from seg_env.codes import DOWN2
from seg_env.engine.templates import shape_tables
from seg_env.lattice import (
    disk_axial,
    disk_offsets,
    disk_row_widths,
    physical_position,
    step_offset,
    translate,
)


@pytest.mark.parametrize(("r2", "cells"), [(0, 1), (1, 7), (3, 13), (7, 31), (13, 55)])
def test_disk_cell_counts(r2, cells):
    assert len(disk_axial(r2)) == cells


def test_disk_row_widths_match_the_lattice_facts():
    assert disk_row_widths(7) == [2, 5, 6, 5, 6, 5, 2]
    assert disk_row_widths(13) == [3, 6, 7, 8, 7, 8, 7, 6, 3]


@pytest.mark.parametrize("r2", [0, 7, 13])
def test_disk_is_the_same_shape_on_both_parities(r2):
    def shape(parity):
        pts = []
        for dr, dc in disk_offsets(r2, parity):
            x, y = physical_position(parity + dr, dc)
            x0, _ = physical_position(parity, 0)
            pts.append((round(x - x0, 6), round(y - physical_position(parity, 0)[1], 6)))
        return sorted(pts)

    assert shape(0) == shape(1)


def test_steps_reach_the_six_neighbours_at_unit_distance():
    for parity in (0, 1):
        x0, y0 = physical_position(parity, 0)
        for d in range(6):
            dr, dc = step_offset(d, parity)
            x, y = physical_position(parity + dr, dc)
            assert np.hypot(x - x0, y - y0) == pytest.approx(1.0)
            angle = np.degrees(np.arctan2(y - y0, x - x0)) % 360
            assert angle == pytest.approx(60 * d)


@pytest.mark.parametrize("rows", [2, 4, 6])
def test_an_even_lift_and_the_drop_are_vertical_translations(rows):
    for parity in (0, 1):
        r, c = translate(parity, 3, -(rows // 2), rows)
        assert r - parity == rows
        assert physical_position(r, c)[0] == pytest.approx(physical_position(parity, 3)[0])
        dr, dc = step_offset(DOWN2, parity)
        assert dr == -2
        assert physical_position(parity + dr, 3 + dc)[0] == pytest.approx(
            physical_position(parity, 3)[0]
        )


def test_shape_tables_edges_are_the_translated_disk_differences():
    t = shape_tables((0, 7, 13))
    assert list(t.ncells) == [1, 31, 55]
    for kind, r2 in enumerate((0, 7, 13)):
        for par in (0, 1):
            here = {translate(par, 10, int(a), int(b)) for a, b in disk_axial(r2)}
            for d in range(6):
                step = step_offset(d, par)
                centre = (par + step[0], 10 + step[1])
                there = {translate(*centre, int(a), int(b)) for a, b in disk_axial(r2)}
                lead = {(par + int(r), 10 + int(c))
                        for r, c in t.lead[kind, par, d, : t.nlead[kind, par, d]]}  # fmt: skip
                trail = {(par + int(r), 10 + int(c))
                         for r, c in t.trail[kind, par, d, : t.ntrail[kind, par, d]]}  # fmt: skip
                assert lead == there - here and trail == here - there
