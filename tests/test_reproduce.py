"""The paper's claims that the calibrated model reproduces, over fixed seeds (bounded runs).

The one claim it does not reproduce, the two groups of Fig 12 (some intruders staying at the
bottom without wall friction), is reported by `seg-env reproduce` and in docs/model.md and is
not tested here.
"""

import statistics
import subprocess
import sys

import numpy as np

from seg_env import Simulation, metrics
from seg_env.reproduce import calibrated, run_until


def test_piles_pack_in_the_papers_order():
    packing = {
        name: np.mean(
            [
                metrics.packing_fraction(Simulation(calibrated(name), seed=s).snapshot())
                for s in (0, 1)
            ]
        )  # fmt: skip
        for name in ("pile_small", "pile_medium", "pile_large")
    }
    assert packing["pile_small"] > 0.95
    assert packing["pile_small"] > packing["pile_medium"] + 0.1
    assert packing["pile_small"] > packing["pile_large"] + 0.1


def test_segregation_is_faster_at_h4_than_at_h2_with_wall_friction():
    def median_t_all(h):
        sc = calibrated("fig14_medium").with_profile(amplitude=h)
        times = [run_until(sc, s, 100, stop_at_t_all=True).t_all for s in range(4)]
        return statistics.median(t if t is not None else np.inf for t in times)

    assert median_t_all(4) < median_t_all(2)


def test_wall_friction_builds_a_central_heap_and_a_uniform_lift_does_not():
    wall = calibrated("fig14_medium")
    flat = wall.with_profile(shape="uniform")
    heap_wall = np.mean([run_until(wall, s, 60, stop_at_t_all=False).heap for s in (0, 1)])
    heap_flat = np.mean([run_until(flat, s, 60, stop_at_t_all=False).heap for s in (0, 1)])
    assert heap_wall > 3.0 and heap_wall > heap_flat + 2.0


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


def median_t_all(name: str, seeds: range, cap: int) -> float:
    sc = calibrated(name)
    times = [run_until(sc, s, cap, stop_at_t_all=True).t_all for s in seeds]
    return statistics.median(t if t is not None else np.inf for t in times)


def test_fig14_segregation_time_is_within_a_factor_of_two_of_the_papers_40_cycles():
    assert 20 <= median_t_all("fig14_medium", range(8), 200) <= 80


def test_large_intruders_segregate_faster_than_medium_ones():
    assert median_t_all("fig15_large", range(8), 200) < median_t_all("fig14_medium", range(8), 200)
