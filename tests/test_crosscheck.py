"""`seg-env crosscheck`: the measures it adds, and a bounded run of the command."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from seg_env import Simulation
from seg_env.crosscheck import displacement_field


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
    from seg_env.crosscheck import crosscheck

    with pytest.raises(ValueError, match="figure"):
        crosscheck(["fig99"], 1, 2, tmp_path)


def test_crosscheck_command_writes_the_document(tmp_path):
    pytest.importorskip("pymunk")
    out = subprocess.run(
        [sys.executable, "-m", "seg_env.cli", "crosscheck", "fig14", "--seeds", "1",
         "--max-cycles", "2", "--jobs", "1", "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    text = (tmp_path / "crosscheck.md").read_text()
    assert "## Heap, flanks and convection: `fig14_medium`" in text
    assert "| DEM | wall contacts |" in text and "ms per cycle" in text
    assert (tmp_path / "images" / "crosscheck_fig14_medium_convection.png").exists()
