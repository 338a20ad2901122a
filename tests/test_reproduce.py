"""The paper's claims, tested on the default model over the test seeds (bounded runs).

The rules of issue 11 (even lifts, the drop, the support of disks) moved several figures; the
claims they broke are strict expected failures that carry the measured value, until the
figures issue (#15) brings them back with physically set parameters (docs/model.md,
"How the figures moved").
"""

import subprocess
import sys

import numpy as np
import pytest

from seg_env import Simulation, metrics
from seg_env.reproduce import (
    UNIFORM_AMPLITUDE,
    calibrated,
    fig12_heights,
    median_value,
    run_until,
    sooner,
    t_all_times,
    two_groups,
)
from seg_env.seeds import first_test_seeds


def test_piles_pack_in_the_papers_order():
    packing = {
        name: np.mean(
            [
                metrics.packing_fraction(Simulation(calibrated(name), seed=s).snapshot())
                for s in first_test_seeds(2)
            ]
        )  # fmt: skip
        for name in ("pile_small", "pile_medium", "pile_large")
    }
    assert packing["pile_small"] > 0.95
    assert packing["pile_small"] > packing["pile_medium"] + 0.1
    assert packing["pile_small"] > packing["pile_large"] + 0.1


MOVED = "moved by the rules of issue 11; to be brought back in #15: "


def test_segregation_is_sooner_at_h4_than_at_h2_with_wall_friction():
    def t_all(h):
        sc = calibrated("fig14_medium").with_profile(amplitude=h)
        return t_all_times(sc, first_test_seeds(8), 200)

    assert sooner(t_all(4), t_all(2), 200)


def test_sooner_counts_censored_runs_as_later_than_the_cap():
    assert sooner([10, None], [None, None], 50)
    assert not sooner([None, None], [10, None], 50)
    assert not sooner([10, 30], [10, 30], 50)  # the same distribution is not sooner
    assert not sooner([5, None], [10, 20], 50)  # ahead early, behind at the cap


@pytest.mark.xfail(strict=True, reason=MOVED + "heap -0.6 rows with wall friction (-0.8 flat)")
def test_wall_friction_builds_a_central_heap_and_a_uniform_lift_does_not():
    wall = calibrated("fig14_medium")
    flat = wall.with_profile(shape="uniform", amplitude=UNIFORM_AMPLITUDE)
    seeds = first_test_seeds(4)
    heap_wall = np.mean([run_until(wall, s, 60, stop_at_t_all=False).heap for s in seeds])
    heap_flat = np.mean([run_until(flat, s, 60, stop_at_t_all=False).heap for s in seeds])
    assert heap_wall > 4.0
    assert abs(heap_flat) < 1.5 and abs(heap_flat) < heap_wall / 3


def test_a_poured_unshaken_bed_does_not_count_as_two_groups():
    heights = [fig12_heights(s, (0,))[0][0] for s in first_test_seeds(2)]
    assert not two_groups(np.concatenate(heights))


@pytest.mark.xfail(strict=True, reason=MOVED + "every intruder rises: 0 % in the lowest fifth")
def test_fig12_intruders_split_into_a_risen_group_and_one_left_at_the_bottom():
    heights = [fig12_heights(s, (200,))[0][200] for s in first_test_seeds(8)]
    assert two_groups(np.concatenate(heights))


def test_reproduce_command_writes_the_document(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "seg_env.cli", "reproduce", "fig11", "--seeds", "1",
         "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    text = (tmp_path / "reproduction.md").read_text()
    assert "Fig 11" in text and "pile_small" in text
    assert (tmp_path / "images" / "fig11_pile_large.png").exists()


def test_reproduce_writes_the_wall_friction_figures(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "seg_env.cli", "reproduce", "fig15", "--seeds", "1",
         "--max-cycles", "30", "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    text = (tmp_path / "reproduction.md").read_text()
    assert "## Fig 15: `fig15_large`" in text and "T_all: median" in text
    assert "near_walls" in text and (tmp_path / "images" / "fig15_final.png").exists()


def median_t_all(name: str, seeds: range, cap: int) -> float:
    sc = calibrated(name)
    return median_value(t_all_times(sc, seeds, cap))


@pytest.mark.xfail(strict=True, reason=MOVED + "median T_all 15 cycles")
def test_fig14_segregation_time_is_within_a_factor_of_two_of_the_papers_40_cycles():
    assert 20 <= median_t_all("fig14_medium", first_test_seeds(8), 200) <= 80


def test_large_intruders_median_segregation_time_is_below_medium_ones():
    seeds = first_test_seeds(8)
    assert median_t_all("fig15_large", seeds, 200) < median_t_all("fig14_medium", seeds, 200)
