"""The paper's claims, tested on the default model over the test seeds (bounded runs).

The claims on 32 test seeds, the ones not met among them as strict
expected failures that carry their values, are in tests/test_claims.py; this file keeps the
checks of the reproduce command and of its helpers.
"""

import subprocess
import sys

import numpy as np

from seg_env import Simulation, metrics
from seg_env.lab.reproduce import (
    calibrated,
    fig12_heights,
    median_value,
    same_bed_rises,
    sooner,
    t_all_times,
    two_groups,
)
from seg_env.lab.seeds import first_test_seeds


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


def test_sooner_counts_censored_runs_as_later_than_the_cap():
    assert sooner([10, None], [None, None], 50)
    assert not sooner([None, None], [10, None], 50)
    assert not sooner([10, 30], [10, 30], 50)  # the same distribution is not sooner
    assert not sooner([5, None], [10, 20], 50)  # ahead early, behind at the cap


def test_a_poured_unshaken_bed_does_not_count_as_two_groups():
    heights = [fig12_heights(s, (0,))[0][0] for s in first_test_seeds(2)]
    assert not two_groups(np.concatenate(heights))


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


def test_large_intruders_median_segregation_time_is_below_medium_ones():
    seeds = first_test_seeds(8)
    assert median_t_all("fig15_large", seeds, 200) < median_t_all("fig14_medium", seeds, 200)


def test_the_same_bed_probe_starts_every_lift_from_one_bed_and_cuts_nothing_back():
    out = same_bed_rises(first_test_seeds(1)[0], states=2)
    assert all(len(rises) > 0 for rises, _ in out.values())  # buried intruders were probed
    assert all(lost == [0, 0] for _, lost in out.values())
