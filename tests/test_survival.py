"""Kaplan-Meier curves of segregation times, with runs censored at the cycle cap."""

import numpy as np
import pytest

from seg_env.lab.stats import survival


def test_survival_counts_censored_runs_at_risk_until_the_cap():
    # 5 runs: ends at 3, 5, 5, 8 and one censored at 10. At 3: 4/5 left; at 5 two of the four
    # at risk end: 0.8 * 2/4; at 8 one of the two at risk (8 and the censored run): 0.4 / 2.
    cycles, values = survival([3, 5, 5, None, 8], 10)
    assert cycles.tolist() == [0, 3, 5, 8, 10]
    assert values == pytest.approx([1.0, 0.8, 0.4, 0.2, 0.2])


def test_survival_without_censoring_reaches_zero_and_without_ends_stays_at_one():
    cycles, values = survival([4, 2, 6], 20)
    assert cycles.tolist() == [0, 2, 4, 6, 20] and values[-1] == 0.0
    assert np.all(np.diff(values) <= 0)
    cycles, values = survival([None, None], 20)
    assert cycles.tolist() == [0, 20] and values.tolist() == [1.0, 1.0]


def test_survival_figure_draws_every_curve(tmp_path):
    from seg_env.lab.reproduce import survival_figure

    text = survival_figure({"a, h = 1": [3, None], "a, h = 2": [2, 4], "b, h = 1": [None]}, 10,
                           "title", tmp_path / "s.png", panels=("a", "b"))  # fmt: skip
    assert (tmp_path / "s.png").stat().st_size > 0 and "images/s.png" in text
