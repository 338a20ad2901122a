"""The per-tap measures that set the lift profile and the intruder lag
(seg_env.lab.pertap), and the Kaplan-Meier median of the DEM's trend, on hand-built data."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seg_env.codes import SMALL
from seg_env.lab import pertap
from seg_env.lab.crosscheck import km_median


def bed(ys: list[float], buried: bool = True) -> pertap.Bed:
    """An intruder (id 0, radius 2) at x = 10 and small grains at x = 10, 11, 30 (far)."""
    return pertap.Bed(np.array([10.0, 10.0, 11.0, 30.0]), np.array(ys),
                      np.array([2, SMALL, SMALL, SMALL]), np.array([2.0, 0.5, 0.5, 0.5]),
                      np.array([buried]))  # fmt: skip


def test_the_rise_is_the_intruders_minus_its_shells():
    before = bed([5.0, 8.0, 8.0, 5.0])
    # the intruder up 2 rows, its shell down 1 row, the far grain up 10 (not in the shell)
    row = pertap.ROW
    after = bed([5.0 + 2 * row, 8.0 - row, 8.0 - row, 5.0 + 10 * row])
    assert pertap.relative_rises(before, after) == pytest.approx([3.0])
    assert pertap.relative_rises(bed([5.0, 8.0, 8.0, 5.0], buried=False), after) == []


def table(per_bed: list[list[float]]) -> pertap.RiseTable:
    a = np.array(per_bed, float)
    means = {h: float(a[k].mean()) for k, h in enumerate(pertap.RISE_LIFTS)}
    ratio = {h: (means[h] / means[2], means[h] / means[2], means[h] / means[2])
             for h in pertap.RISE_LIFTS[1:]}  # fmt: skip
    return pertap.RiseTable("x", 0.0, "rigid", a.shape[1], means, ratio, a)


def test_the_fit_picks_the_lag_whose_ratios_match_and_stays_off_without_growth():
    rng = np.random.default_rng(0)

    def noisy(levels):
        return [list(v + 0.01 * rng.standard_normal(64)) for v in levels]

    dem = table(noisy([1.0, 2.0, 3.0, 4.0]))
    dem = pertap.RiseTable("dem", 0.0, "rigid", 64, dem.mean,
                           {h: (r[0], r[0] * 0.9, r[0] * 1.1) for h, r in dem.ratio.items()},
                           dem.per_bed)  # fmt: skip
    tables = {0.0: table(noisy([1.0, 1.0, 1.0, 1.0])), 0.5: table(noisy([1.0, 2.0, 3.0, 4.0])),
              0.8: table(noisy([1.0, 1.5, 2.0, 2.5]))}  # fmt: skip
    fit = pertap.fit_lag(dem, tables)
    assert fit.best == 0.5 and fit.chosen == 0.5 and fit.dem_grows
    flat = pertap.RiseTable("dem", 0.0, "rigid", 64, dem.mean,
                            {h: (1.0, 0.5, 1.5) for h in dem.ratio}, dem.per_bed)  # fmt: skip
    assert pertap.fit_lag(flat, tables).chosen == 0.0  # no growth in the DEM: the lag stays off


def test_the_profile_choice_keeps_the_incumbent_unless_another_is_clearly_nearer():
    rng = np.random.default_rng(1)
    shape = np.array([-2.0, 0.0, 0.2, 0.1, -0.1, -0.5])
    dem = [shape + 0.05 * rng.standard_normal(6) for _ in range(8)]
    near = [shape + 0.05 * rng.standard_normal(6) for _ in range(8)]
    far = [shape[::-1] + 0.05 * rng.standard_normal(6) for _ in range(8)]
    assert pertap.profile_choice(dem, {"wall_layer": far, "linear": near}).chosen == "linear"
    both = {"wall_layer": near, "linear": [p * 1.01 for p in near]}
    assert pertap.profile_choice(dem, both).chosen == "wall_layer"  # overlap: it stays
    assert np.allclose(np.sqrt(np.mean(pertap.normalised(shape) ** 2)), 1.0)


def test_the_kaplan_meier_median_counts_censored_runs():
    assert km_median([10, 20, 30, None], 1000) == 20
    assert km_median([10, None, None, None], 1000) == math.inf
    assert km_median([None, None], 1000) == math.inf
