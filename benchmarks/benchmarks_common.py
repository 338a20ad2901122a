"""Helpers shared by the benchmark scripts."""

from __future__ import annotations

import os


def rss_mib() -> float:
    """Resident memory of this process, MiB (Linux)."""
    with open("/proc/self/statm") as handle:
        pages = int(handle.read().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


def env_lifts(env_id: str, steps: int, seed: int = 0):
    """``steps`` random actions of ``env_id`` and the lifts the env maps them to."""
    import gymnasium as gym
    import numpy as np

    env = gym.make(env_id).unwrapped
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1, 1, (steps, env.n_zones)).astype(np.float32)
    lifts = [env.lift_from_action(a)[0] for a in actions]
    return env.scenario, actions, lifts


def engine_cycles_per_s(scenario, lifts, episode: int = 200, bed: int = 0,
                        ends=None) -> float:  # fmt: skip
    """``Simulation.run_cycle`` on ``scenario`` with these lifts, restarting from one of the
    env's start beds every ``episode`` cycles as the env's resets do, or after each cycle
    index in ``ends`` (the steps after which the env's episodes ended); cycles/s."""
    import time

    from seg_env import Simulation
    from seg_env.envs.beds import starting_state

    start = starting_state(scenario, bed)
    sim = Simulation(scenario, seed=0)
    sim.set_state(start)
    ends = set(range(episode - 1, len(lifts), episode)) if ends is None else set(ends)
    t0 = time.perf_counter()
    for k, lift in enumerate(lifts):
        sim.run_cycle(lift)
        if k in ends:
            sim.set_state(start)
    return len(lifts) / (time.perf_counter() - t0)
