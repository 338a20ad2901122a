"""`seg-env crosscheck`: the measures it adds, and a bounded run of the command."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from seg_env import Simulation
from seg_env.lab.crosscheck import diffusion_run, displacement_field
from seg_env.lab.measures import lateral_spread


def test_displacement_field_of_a_known_move():
    sim = Simulation("fig14_medium", seed=1000)
    first = sim.snapshot()
    last = {**first, "particle_centre": first["particle_centre"].copy()}
    last["particle_centre"][:, 0] += 2  # every particle two rows up, same column
    x, y, dx, dy = displacement_field(first, last, bins=(4, 3))
    filled = np.isfinite(dx)
    assert filled.sum() >= 6
    assert np.allclose(dx[filled], 0.0) and np.allclose(dy[filled], 2.0)
    assert x.shape == y.shape == (12,)


def test_crosscheck_rejects_an_unknown_figure(tmp_path):
    from seg_env.lab.crosscheck import crosscheck

    with pytest.raises(ValueError, match="figure"):
        crosscheck(["fig99"], 1, 2, tmp_path)


def crosscheck_text(tmp_path, figure: str) -> str:
    """``seg-env crosscheck FIGURE`` on one seed and two cycles; the document it wrote."""
    pytest.importorskip("pymunk")
    out = subprocess.run(
        [sys.executable, "-m", "seg_env.cli", "crosscheck", figure, "--seeds", "1",
         "--max-cycles", "2", "--jobs", "1", "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    return (tmp_path / "crosscheck.md").read_text()


def test_crosscheck_command_writes_the_document(tmp_path):
    text = crosscheck_text(tmp_path, "fig14")
    assert "## Heap, flanks and convection: `fig14_medium`" in text
    assert "| DEM | wall contacts |" in text and "ms per cycle" in text
    assert (tmp_path / "images" / "crosscheck_fig14_medium_convection.png").exists()


def test_lateral_spread_of_known_walks():
    rng = np.random.default_rng(1000)
    walk = np.cumsum(np.vstack([np.zeros((1, 4000)), rng.choice([-1.0, 1.0], (30, 4000))]), axis=0)
    step2, rate = lateral_spread(walk, np.ones(4000, bool), 10)
    assert step2 == 1.0 and abs(rate - 1.0) < 0.05  # a +-1 random walk diffuses at 1 per tap
    drift = np.outer(np.arange(5.0), np.ones(3)) * 0.5  # every tracer 0.5 a tap, one way
    assert lateral_spread(drift, np.ones(3, bool), 1) == (0.25, 1.5**2 / 3)  # 3 taps of drift
    assert all(np.isnan(lateral_spread(drift, np.zeros(3, bool), 1)))
    with pytest.raises(ValueError, match="settle"):
        lateral_spread(drift, np.ones(3, bool), 4)


def test_the_rigid_fall_lands_a_bed_of_small_grains_where_it_was():
    """The CA's side of the diffusion table: a uniform lift of a poured bed without intruders
    is a translation, so no grain moves sideways."""
    assert diffusion_run(("ca", 2, 1000, 6)) == (0.0, 0.0)
    assert diffusion_run(("ca", 3, 1001, 6)) == (0.0, 0.0)
    assert diffusion_run(("ca:rigid", 3, 1001, 6)) == (0.0, 0.0)


def test_the_synchronous_fall_with_drops_moves_grains_sideways_more_at_higher_lifts():
    """``synchronous_drop``'s bed unzips from the bottom as it falls, so a tapped bed
    rearranges: grains move sideways, more under a higher lift."""
    low = [diffusion_run(("ca:synchronous_drop", 1, s, 8))[0] for s in (1000, 1001)]
    high = [diffusion_run(("ca:synchronous_drop", 5, s, 8))[0] for s in (1000, 1001)]
    assert 0.0 < np.mean(low) < np.mean(high)


def test_crosscheck_diffusion_section(tmp_path):
    text = crosscheck_text(tmp_path, "diffusion")
    assert "## Sideways motion of a bed without intruders" in text
    rows = [line for line in text.splitlines() if line.startswith("| ") and line[2].isdigit()]
    assert len(rows) == 10 and all(float(r.split("|")[2]) > 0 for r in rows[:5])  # DEM's move
    assert "| h | DEM step² | CA `rigid` |" in text and "CA `synchronous_drop`" in text


def test_runs_without_wall_friction_record_the_lowest_quarter_by_cycle():
    from seg_env import metrics
    from seg_env.lab.crosscheck import RunSpec, lowest_quarter_share, make_model, run

    spec = RunSpec("ca", "fig12_no_friction", 4, False, 1000, 3, False)
    result = run(spec)
    assert result.lowest_quarter.shape == (4,)
    first = make_model(spec).snapshot()
    ids = metrics.intruder_ids(first)
    z = metrics.centre_heights(first)[ids] / metrics.bed_height(first)
    assert result.lowest_quarter[0] == pytest.approx(np.mean(z < 0.25))
    assert lowest_quarter_share(result.last) == pytest.approx(result.lowest_quarter[-1])
    with_friction = run(RunSpec("ca", "fig14_medium", 3, True, 1000, 2, False))
    assert with_friction.lowest_quarter.size == 0
