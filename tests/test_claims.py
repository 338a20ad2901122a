"""The paper's claims on the 32 test seeds: `seg_env.lab.claims`, the same
numbers as the Claims section of docs/reproduction.md. One set of runs (about 30 s) serves
every test. The claims the model does not meet yet are strict expected failures that carry
the measured value, so that a change that brings one back shows."""

import math
import warnings

import numpy as np
import pytest

from seg_env.lab import claims
from seg_env.scenario import FALL_MODES

NOT_YET = "not met by the model yet: "


@pytest.fixture(scope="module")
def runs():
    return claims.run_claims()


def test_logrank_p_is_small_for_the_sooner_set_and_counts_censored_runs():
    early, late = [10, 12, 14, 16] * 8, [20, 25, 30, 40] * 8
    assert claims.logrank_p(early, late, 200) < 0.001
    assert claims.logrank_p(late, early, 200) > 0.999
    # censored runs are later than every reached one: half censored is not sooner
    assert claims.logrank_p([20] * 16 + [None] * 16, [30] * 32, 200) > 0.05
    with pytest.raises(ValueError, match="times"):
        claims.logrank_p([], [1], 200)
    # no run segregated in either set: no information, nan (without a warning), never "sooner"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert math.isnan(claims.logrank_p([None] * 4, [None] * 4, 200))


def test_every_intruder_reaches_the_surface_under_each_shape(runs):
    rows, _, _ = claims.profile_robustness(runs)
    assert [r.every_one_up for r in rows] == [1.0, 1.0, 1.0]
    assert all(r.censored <= 0.1 for r in rows)


def test_each_shape_convects_up_the_middle_and_down_the_walls(runs):
    rows, _, _ = claims.profile_robustness(runs)
    assert all(r.convects for r in rows), [
        (r.extra_up, r.walls_minus_centre, r.windowed_roll) for r in rows
    ]


def test_median_segregation_times_agree_within_a_factor_of_two_across_shapes(runs):
    _, ratio, _ = claims.profile_robustness(runs)
    assert ratio <= 2.0


def test_the_centre_grows_a_row_and_two_more_than_under_a_uniform_lift(runs):
    rows, _, _ = claims.profile_robustness(runs)
    assert all(r.growth >= 1.0 and r.growth_over_uniform >= 2.0 for r in rows), [
        (r.growth, r.growth_over_uniform) for r in rows
    ]


@pytest.mark.xfail(strict=True, reason=NOT_YET + "under the linear taper fig15_large is not "
                   "sooner than fig14_medium (log-rank p 0.98; parabola 0.0087, wall layer "
                   "0.00069)")  # fmt: skip
def test_large_intruders_are_sooner_than_medium_under_every_shape(runs):
    p, holds = claims.size_under_shapes(runs)
    assert holds, p


def test_fig14_median_segregation_time_is_20_to_60_cycles(runs):
    assert claims.fig14_time(runs)[2]


def test_fig15_is_sooner_than_fig14_by_the_logrank_test(runs):
    p, holds = claims.fig15_sooner(runs)
    assert holds, p


def test_nine_in_ten_intruders_are_visible_from_above_at_the_end(runs):
    top = claims.at_the_top(runs)
    assert all(visible >= 0.9 for visible, _, _ in top.values()), top


def test_most_intruders_end_at_the_surface_near_the_walls(runs):
    top = claims.at_the_top(runs)
    assert all(walls > 0.5 for _, walls, _ in top.values()), top


@pytest.mark.xfail(strict=True, reason=NOT_YET + "at h = 2 large 22 against medium 20.5 "
                   "cycles (below at h = 3, 4, 5: 19, 18.5, 18 against 23, 20, 25)")  # fmt: skip
def test_large_intruders_segregate_sooner_than_medium_at_every_h_from_2_to_5(runs):
    assert claims.fig16(runs).large_below == [2, 3, 4, 5]


@pytest.mark.xfail(strict=True, reason=NOT_YET + "flat in h with the seeds' scatter: medium "
                   "medians 20.5, 23, 20, 25 at h = 2..5 (+12 %, -13 %, +25 %); large 22, 19, "
                   "18.5, 18")  # fmt: skip
def test_fig16_median_does_not_rise_by_more_than_10_percent_per_step(runs):
    assert claims.fig16(runs).monotone


@pytest.mark.xfail(strict=True, reason=NOT_YET + "log-rank p 0.98 (medium) and 0.06 (large): "
                   "flat in h, medium medians 20.5, 23, 20, 25 and large 22, 19, 18.5, 18 at "
                   "h = 2..5")  # fmt: skip
def test_fig16_h5_is_sooner_than_h2_by_the_logrank_test(runs):
    p = claims.fig16(runs).p_5_vs_2
    assert all(v < claims.SIGNIFICANCE for v in p.values()), p


def test_a_uniform_lift_drives_no_roll(runs):
    """Read as a flow: the windowed roll (10-cycle windows from cycle 50); the 200-cycle
    mass-weighted centre - walls, +1.32 rows, counts the intruders' rise and is reported."""
    (mean, se), holds = claims.uniform_roll(runs)
    assert holds, (mean, se)


def test_fig12_upper_group_grows_past_40_percent(runs):
    f = claims.fig12(runs)
    assert f.upper[1] >= 0.4 and f.upper[1] > f.upper[0], f


@pytest.mark.xfail(strict=True, reason=NOT_YET + "middle half 53 % -> 36 % (the lowest quarter, "
                   "10 % -> 0 %, is reported, not a target)")  # fmt: skip
def test_fig12_empties_the_middle(runs):
    f = claims.fig12(runs)
    assert f.middle[1] <= 0.5 * f.middle[0], f


def test_run_claims_applies_its_dynamics_to_every_set_of_runs(monkeypatch):
    seen = []
    runs_of, t_all_times = claims.runs_of, claims.t_all_times

    def record(run):
        def wrapped(scenario, seeds, cycles):
            seen.append((scenario.name, scenario.dynamics.fall))
            return run(scenario, seeds, cycles)

        return wrapped

    monkeypatch.setattr(claims, "runs_of", record(runs_of))
    monkeypatch.setattr(claims, "t_all_times", record(t_all_times))
    default = claims.run_claims(seeds=1, cycles=6)
    other = claims.run_claims(seeds=1, cycles=6, fall="synchronous")
    half = len(seen) // 2
    # fig14 under each shape and uniform, fig15, fig15 under the other shapes, Fig 16's runs
    calls = (
        len(claims.SHAPES)
        + 1
        + 1
        + (len(claims.SHAPES) - 1)
        + 2 * len(claims.AMPLITUDES)
        + 2 * (len(claims.TOP_AMPLITUDES) - 1)
    )  # item 3 at the other lifts
    assert len(seen) == 2 * calls
    assert {f for _, f in seen[:half]} == {"rigid"} and {f for _, f in seen[half:]} == {
        "synchronous"}  # fmt: skip
    assert not np.array_equal(default.fig12[1], other.fig12[1])  # Fig 12 follows it too


def test_claims_report_writes_its_tables_and_pictures(tmp_path, monkeypatch):
    small = claims.run_claims(seeds=2, cycles=20)
    monkeypatch.setattr(claims, "run_claims", lambda seeds, cycles, **dynamics: small)
    rows = [claims.sensitivity_row("friction", v, range(1), 10) for v in (0.0, 0.1)]
    monkeypatch.setattr(claims, "sensitivity", lambda seeds, cycles: rows)
    text = claims.report(2, 20, tmp_path)
    assert "| `friction` | 0.0 (default) |" in text and "| `friction` | 0.1 |" in text
    assert "### 1. The lift profile's shape" in text and "log-rank" in text
    assert "### 8. The claims under each fall" in text
    assert "### 9. The claims under the intruder lag" in text
    assert all(f"| `{fall}`" in text for fall in FALL_MODES)
    assert (tmp_path / "claims_convection.png").exists()
    assert (tmp_path / "claims_fig12.png").exists()


def test_every_rule_parameter_is_in_the_sensitivity_table():
    from dataclasses import fields

    from seg_env.scenario import Dynamics

    assert FALL_MODES[0] == Dynamics.fall  # the default first, as the tables say
    varied = {name for name, _ in claims.SENSITIVITY}
    # max_substeps is a safety cap, never reached by a settling bed (docs/model.md, Knobs)
    assert {f.name for f in fields(Dynamics)} - varied == {"max_substeps"}
    for name, values in claims.SENSITIVITY:
        assert getattr(Dynamics, name) in values, name
