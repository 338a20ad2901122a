"""Env speed and memory (`make bench`): every registered id through gymnasium.make.

Prints, measured in this one run, for each id on its default scenario: env.step steps/s with
`features` observations and random actions (resets included as they come) against the engine
alone (`Simulation.run_cycle` on the env's own scenario with the lifts the env maps the same
actions to, restarted from a start bed after each step that ended one of the env's episodes;
interleaved rounds, medians); then for the first id the time of a reset, the cold start of
import + make + reset + first step in a fresh process with an empty numba cache, and the
resident memory before and after 10^5 steps.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

import gymnasium as gym
import numpy as np
from benchmarks_common import engine_cycles_per_s, env_lifts, rss_mib

import seg_env  # noqa: F401  (registers the envs)
from seg_env.envs.env import starting_state
from seg_env.envs.registry import ENV_IDS

ENV_ID = ENV_IDS[0]
TARGET_STEPS_PER_S = 2000  # per core; the aim is 5000
TARGET_VS_ENGINE = 0.85  # env.step / the engine's cycles/s with the same lifts
ENVPOOL_PER_CORE = "4,000-12,000"  # EnvPool's published steps/s per core, Atari and MuJoCo


def run_steps(env: gym.Env, n: int, rng: np.random.Generator,
              actions: np.ndarray | None = None, ends: list | None = None) -> float:  # fmt: skip
    """Seconds of ``n`` steps (random actions, or ``actions``), each ended episode reset at
    once; ``ends``, when given, gets the indices of the steps that ended an episode."""
    if actions is None:
        actions = rng.uniform(-1, 1, (n, env.action_space.shape[0])).astype(np.float32)
    t0 = time.perf_counter()
    for k, a in enumerate(actions):
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
            if ends is not None:
                ends.append(k)
    return time.perf_counter() - t0


def cold_start() -> float:
    code = (
        "import time; t = time.perf_counter(); import gymnasium as gym, seg_env; "
        f"e = gym.make('{ENV_ID}'); e.reset(seed=0); e.step(e.action_space.sample()); "
        "print(time.perf_counter() - t)"
    )
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                             text=True, check=True)  # fmt: skip
    return float(out.stdout.strip().splitlines()[-1])


def env_vs_engine(env_id: str, steps: int, rounds: int) -> tuple[str, float, float, float]:
    """``env_id`` on its default scenario: ``(scenario, env steps/s, engine cycles/s,
    env / engine)``, medians of ``rounds`` interleaved rounds of ``steps`` random actions; the
    engine restarts from a start bed where the env's episodes ended (a terminated episode of
    the separation task is often some 20 steps)."""
    rng = np.random.default_rng(0)
    env = gym.make(env_id)
    env.reset(seed=0)
    run_steps(env, 500, rng)  # warm-up
    scenario, actions, lifts = env_lifts(env_id, steps)
    engine_cycles_per_s(scenario, lifts[:500])
    ends: list[int] = []  # the env's episodes, the same in every round (reset with seed 0)
    env.reset(seed=0)
    run_steps(env, steps, rng, actions, ends)
    env_speeds, engine_speeds = [], []
    for _ in range(rounds):
        env.reset(seed=0)
        env_speeds.append(steps / run_steps(env, steps, rng, actions))
        engine_speeds.append(engine_cycles_per_s(scenario, lifts, ends=ends))
    ratio = statistics.median([a / b for a, b in zip(env_speeds, engine_speeds, strict=True)])
    env.close()
    return (scenario.name, statistics.median(env_speeds), statistics.median(engine_speeds),
            ratio)  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=20_000, help="steps of the speed run")
    parser.add_argument("--memory-steps", type=int, default=100_000)
    parser.add_argument("--rounds", type=int, default=5, help="interleaved rounds")
    parser.add_argument("--no-cold", action="store_true")
    args = parser.parse_args()
    speeds = {env_id: env_vs_engine(env_id, args.steps, args.rounds) for env_id in ENV_IDS}
    rng = np.random.default_rng(0)
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    speed = speeds[ENV_ID][1]
    t0 = time.perf_counter()
    for k in range(50):
        env.reset(seed=k)
    reset_ms = (time.perf_counter() - t0) / 50 * 1e3
    t0 = time.perf_counter()
    for bed in range(1000, 1005):
        starting_state(env.unwrapped.scenario, bed)
    new_bed_ms = (time.perf_counter() - t0) / 5 * 1e3
    cycle_ms = 1e3 / speed
    before = rss_mib()
    run_steps(env, args.memory_steps, rng)
    after = rss_mib()
    rows = []
    for env_id, (scenario, speed_id, engine, ratio) in speeds.items():
        rows += [
            (
                f"{env_id}: env.step steps/s (features, random actions, 1 core)",
                f"{speed_id:.0f}",
                f">= {TARGET_STEPS_PER_S} (EnvPool: {ENVPOOL_PER_CORE})",
            ),
            (
                f"{env_id}: engine cycles/s ({scenario}, the same lifts, 1 core)",
                f"{engine:.0f}",
                "",
            ),
            (
                f"{env_id}: env.step / engine (median of the rounds' ratios)",
                f"{ratio:.2f}x",
                f">= {TARGET_VS_ENGINE}x",
            ),
        ]
    rows += [
        (f"{ENV_ID}: reset (ms, from the bank of settled beds)", f"{reset_ms:.2f}",
         f"<= ~20 steps ({20 * cycle_ms:.0f} ms)"),
        (f"{ENV_ID}: making a new bed for the bank, once per bed and process (ms)",
         f"{new_bed_ms:.0f}", ""),
        (f"{ENV_ID}: resident memory before / after {args.memory_steps:,} steps (MiB)",
         f"{before:.0f} / {after:.0f}", "flat"),
    ]  # fmt: skip
    if not args.no_cold:
        rows.append(("cold start: import + make + reset + step, empty cache (s)",
                     f"{cold_start():.1f}", ""))  # fmt: skip
    print("| measure | value | target |\n| --- | ---: | --- |")
    for name, value, target in rows:
        print(f"| {name} | {value} | {target} |")


if __name__ == "__main__":
    main()
