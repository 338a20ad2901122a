"""Helpers shared by the tests: a small scenario and the invariant checks of a lattice."""

from __future__ import annotations

import numpy as np

from seg_env import Simulation, codes
from seg_env.engine.lift import even_lift, lift_bed

#: A small mixed bed: fast enough for hypothesis, every species kind present.
SMALL_MIXED = {
    "name": "small_mixed",
    "container": {
        "width": 22,
        "height": 24,
        "headroom": 6,
        "profile": {"shape": "parabolic", "amplitude": 3, "edge_ratio": 0.34},
    },
    "particles": [
        {"species": "small", "count": 150},
        {"species": "medium", "count": 2},
        {"species": "large", "count": 1},
    ],
    "initial": {"method": "layered", "pour_rate": 6},
    "cycles": 20,
}


def check_invariants(sim: Simulation, walls: np.ndarray, cells_per_species: dict) -> None:
    """Raise AssertionError unless the state is a valid packing of rigid particles."""
    s = sim.state
    t = sim._work.tables
    owner = s.owner
    # walls intact, and nothing but walls on them
    assert np.array_equal(owner == codes.WALL, walls)
    # every particle is an exact translation of its template: its cells are precisely the
    # disk around its centre (so no cell holds two particles: a cell stores one owner)
    counted = np.bincount(owner[owner >= 0].ravel(), minlength=s.kind.shape[0])
    for p in range(s.kind.shape[0]):
        r, c = (int(v) for v in s.centre[p])
        k = int(s.kind[p])
        offs = t.cells[k, r & 1, : t.ncells[k]]
        assert np.all(owner[offs[:, 0] + r, offs[:, 1] + c] == p), f"particle {p} broken"
        assert counted[p] == t.ncells[k], f"particle {p} has {counted[p]} cells"
    # the grid holds nothing outside the container: particles only on inner / headroom cells
    inside = np.zeros_like(walls)
    inside[1:-1, 1:-1] = True
    assert not np.any((owner >= 0) & ~inside)
    # species cell counts constant
    snap = sim.snapshot()
    got = {
        int(k): int(v) for k, v in zip(*np.unique(snap["species"], return_counts=True), strict=True)
    }
    assert {k: v for k, v in got.items() if k > 0} == cells_per_species


def reference_counts(sim: Simulation) -> tuple[np.ndarray, dict]:
    """Wall mask and cells per species of a fresh simulation, to check against later."""
    snap = sim.snapshot()
    got = {
        int(k): int(v) for k, v in zip(*np.unique(snap["species"], return_counts=True), strict=True)
    }
    return sim.state.owner == codes.WALL, {k: v for k, v in got.items() if k > 0}


def support_scenario(species: str, grains: int, **extra: object) -> dict:
    """A 21 x 20 container without a lift, ``grains`` small grains and one disk of
    ``species`` (the hand-built beds of the support rule); ``extra`` adds top-level keys."""
    return {
        "name": "support",
        "container": {
            "width": 21,
            "height": 20,
            "headroom": 4,
            "profile": {"shape": "uniform", "amplitude": 0},
        },  # fmt: skip
        "particles": [{"species": "small", "count": grains}, {"species": species, "count": 1}],
        "cycles": 0,
        **extra,
    }


def kernel_lift(sim: Simulation, lift: np.ndarray) -> tuple[int, int]:
    """The kernel's lift alone (rounded to even, then ``lift_bed``) on ``sim``'s state:
    ``(particles lifted, rows cut back)``."""
    s, w, t = sim.state, sim._work, sim._work.tables
    rows = np.empty_like(lift)
    even_lift(lift, s.rng, rows)
    return lift_bed(s.owner, s.centre, s.kind, s.vdir, s.speed, t.cells, t.ncells, t.extent,
                    rows, w.order)  # fmt: skip


def same(a, b) -> bool:
    """Deep equality of nested dicts / tuples / arrays (NaN equal to NaN), dtypes included;
    object arrays (``final_obs``: one observation or None per env) element by element."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (tuple, list)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    if a is None or b is None:
        return a is None and b is None
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype == object or b.dtype == object:
        return a.dtype == b.dtype and a.shape == b.shape and all(map(same, a, b))
    numeric = a.dtype.kind in "biufc"
    return a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b, equal_nan=numeric)


def random_actions(rng: np.random.Generator, n: int, action: str = "continuous") -> np.ndarray:
    """``n`` random actions of the 5-zone envs, a little outside the continuous space too."""
    if action == "continuous":
        return rng.uniform(-1.1, 1.1, (n, 5)).astype(np.float32)
    return rng.integers(0, 6, (n, 5))


def run_staggered(envs, steps: int, action: str = "continuous", seed: int = 7) -> list:
    """Random actions, env 0 reset alone (``reset_mask``, with a seed) at step 4 so that the
    episodes end at different steps; under DISABLED the ended envs are reset through
    ``reset_mask`` after each step. Every step's and reset's results."""
    from gymnasium.vector import AutoresetMode

    disabled = envs.metadata["autoreset_mode"] == AutoresetMode.DISABLED
    rng = np.random.default_rng(seed)
    first = np.eye(envs.num_envs, dtype=bool)[0]
    out = [envs.reset(seed=seed)]
    for k in range(steps):
        if k == 4:
            out.append(envs.reset(seed=seed + 50, options={"reset_mask": first}))
        step = envs.step(random_actions(rng, envs.num_envs, action))
        out.append(step)
        ended = step[2] | step[3]
        if disabled and ended.any():
            out.append(envs.reset(options={"reset_mask": ended}))
    envs.close()
    return out
