"""Env speed and memory (`make bench`): VibratoryMixing-v1 through gymnasium.make.

Prints, measured in this one run: env.step steps/s with `features` observations and random
actions (resets included as they come) against the engine alone (`Simulation.run_cycle` on the
env's own scenario with the lifts the env maps the same actions to, restarted from a start bed
every 200 cycles as the env's episodes are; interleaved rounds, medians), the time of a reset,
the cold start of import + make + reset + first step in a fresh process with an empty numba
cache, and the resident memory before and after 10^5 steps.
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

ENV_ID = "seg_env/VibratoryMixing-v1"
TARGET_STEPS_PER_S = 2000  # per core; the aim is 5000
TARGET_VS_ENGINE = 0.85  # env.step / the engine's cycles/s with the same lifts


def run_steps(env: gym.Env, n: int, rng: np.random.Generator,
              actions: np.ndarray | None = None) -> float:  # fmt: skip
    if actions is None:
        actions = rng.uniform(-1, 1, (n, env.action_space.shape[0])).astype(np.float32)
    t0 = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=20_000, help="steps of the speed run")
    parser.add_argument("--memory-steps", type=int, default=100_000)
    parser.add_argument("--rounds", type=int, default=5, help="interleaved rounds")
    parser.add_argument("--no-cold", action="store_true")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    run_steps(env, 500, rng)  # warm-up
    scenario, actions, lifts = env_lifts(ENV_ID, args.steps)
    engine_cycles_per_s(scenario, lifts[:500])
    env_speeds, engine_speeds = [], []
    for _ in range(args.rounds):
        env.reset(seed=0)
        env_speeds.append(args.steps / run_steps(env, args.steps, rng, actions))
        engine_speeds.append(engine_cycles_per_s(scenario, lifts))
    speed = statistics.median(env_speeds)
    engine = statistics.median(engine_speeds)
    ratio = statistics.median([a / b for a, b in zip(env_speeds, engine_speeds, strict=True)])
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
    rows = [
        ("env.step steps/s (features, random actions, 1 core)", f"{speed:.0f}",
         f">= {TARGET_STEPS_PER_S}"),
        (f"engine cycles/s ({scenario.name}, the same lifts, 1 core)", f"{engine:.0f}", ""),
        ("env.step / engine (median of the rounds' ratios)", f"{ratio:.2f}x",
         f">= {TARGET_VS_ENGINE}x"),
        ("reset (ms, from the bank of settled beds)", f"{reset_ms:.2f}",
         f"<= ~20 steps ({20 * cycle_ms:.0f} ms)"),
        ("making a new bed for the bank, once per bed and process (ms)", f"{new_bed_ms:.0f}",
         ""),
        (f"resident memory before / after {args.memory_steps:,} steps (MiB)",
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
