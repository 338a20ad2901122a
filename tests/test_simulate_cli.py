"""`seg-env simulate` in a subprocess: the files it writes, and its errors."""

import csv
import subprocess
import sys

import imageio.v3 as iio
import numpy as np
import pytest
import yaml
from helpers import SMALL_MIXED

from seg_env import Simulation, load_scenario
from seg_env.render import frame
from seg_env.simulate import CSV_FIELDS


def seg_env(*args: str, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "seg_env.cli", *args],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=cwd,
    )


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("run")
    scenario = folder / "small.yaml"
    scenario.write_text(yaml.safe_dump(SMALL_MIXED))
    out = folder / "out"
    result = seg_env("simulate", str(scenario), "--cycles", "6", "--seed", "3", "--out", str(out))
    return result, out


def test_simulate_writes_csv_pngs_gif_and_plot(small_run):
    result, out = small_run
    assert result.returncode == 0, result.stderr
    assert "T_first:" in result.stdout and "T_all:" in result.stdout
    assert "run time:" in result.stdout
    with open(out / "metrics.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 7  # the initial bed and 6 cycles
    assert list(rows[0])[: len(CSV_FIELDS)] == CSV_FIELDS
    assert [k for k in rows[0] if k.startswith("height_")] == ["height_150", "height_151",
                                                                "height_152"]  # fmt: skip
    assert [int(r["cycle"]) for r in rows] == list(range(7))
    assert all(int(r["substeps"]) > 0 for r in rows[1:])
    pngs = sorted(p.name for p in out.glob("snapshot_*.png"))
    assert pngs == ["snapshot_cycle0003.png", "snapshot_final.png", "snapshot_initial.png"]
    first = iio.imread(out / "snapshot_initial.png")
    width_px = frame(Simulation(load_scenario(SMALL_MIXED), seed=3).snapshot()).shape[1]
    assert first.ndim == 3 and first.shape[2] == 3 and first.shape[1] == width_px
    gif = iio.imread(out / "run.gif", index=None)
    assert gif.shape[0] == 7 and gif.shape[1:3] == first.shape[:2]
    plot = iio.imread(out / "heights.png")
    assert plot.shape[0] > 300 and plot.shape[1] > 500


def test_simulate_reports_segregation_times_like_the_csv(small_run):
    result, out = small_run
    with open(out / "metrics.csv") as handle:
        counts = [int(r["intruders_at_surface"]) for r in csv.DictReader(handle)]
    first = next((k for k, n in enumerate(counts) if n > 0), None)
    expected = "not reached in 6 cycles" if first is None else f"{first} cycles"
    assert f"T_first: {expected}" in result.stdout


@pytest.mark.parametrize("name", ["fig99", "missing.yaml"])
def test_bad_scenario_is_one_line_and_exit_2(name, tmp_path):
    result = seg_env("simulate", name, "--out", str(tmp_path))
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.stderr
    assert name in lines[0] and "fig14_medium" in lines[0] and "pile_small" in lines[0]


def test_h_beyond_headroom_is_an_error(tmp_path):
    result = seg_env("simulate", "--h", "50", "--cycles", "1", "--out", str(tmp_path))
    assert result.returncode == 2 and "amplitude" in result.stderr


def test_profile_and_h_options_change_the_lift():
    from seg_env.cli import build_parser, scenario_with_options

    args = build_parser().parse_args(["simulate", "--profile", "uniform", "--h", "2"])
    assert set(scenario_with_options(args).lift_profile().tolist()) == {2}
    args = build_parser().parse_args(["simulate", "fig12_no_friction", "--profile", "wall"])
    lift = scenario_with_options(args).lift_profile()
    assert lift.max() == 4 and lift[0] < 4


def test_frame_is_an_rgb_image_of_the_lattice():
    sim = Simulation("fig14_medium", seed=0)
    image = frame(sim.snapshot())
    assert image.dtype == np.uint8 and image.ndim == 3 and image.shape[2] == 3
    # walls dark, void white, and the intruders' own colours appear
    assert (image == 250).all(axis=2).any()
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 8
