"""Native batched VectorEnv against SyncVectorEnv (`make bench`), measured in one run.

Env-steps/s of VibratoryMixing-v1 (`features`, random actions) for N = 1, 4, 16, 64 envs:
the native env on 1 and 2 numba threads, and a SyncVectorEnv of the same envs; the ratios;
the native env at N = 16 on 2 threads against the engine's single-core cycles/s on the env's
scenario with the lifts the same actions map to; the ceiling of the ratio to Sync at N = 16,
were two threads twice one; the native env at N = 16 with ``max_episode_steps=20`` under
each autoreset mode against its NEXT_STEP rate (DISABLED's loop resets the finished envs
through ``reset_mask`` after each step); and the resident memory of the native env before and
after 10^5 env-steps.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numba
import numpy as np
from benchmarks_common import engine_cycles_per_s, env_lifts, rss_mib
from gymnasium.vector import AutoresetMode

import seg_env  # noqa: F401

ENV_ID = "seg_env/VibratoryMixing-v1"
TARGET_VS_SYNC = 2.0  # at N = 16 (a guard)
GOAL_VS_SYNC = 3.0  # at N = 16: the speed goal (docs/speed.md)
TARGET_THREADS = 1.7  # from 1 to 2 threads, N >= 16
TARGET_VS_ENGINE = 1.7  # native N = 16 on 2 threads / the engine's single-core cycles/s
TARGET_AUTORESET = 0.9  # each autoreset mode / NEXT_STEP, N = 16, 20-step episodes


def steps_per_s(envs: gym.vector.VectorEnv, env_steps: int, rng: np.random.Generator,
                actions: np.ndarray | None = None) -> float:  # fmt: skip
    n = envs.num_envs
    calls = max(20, env_steps // n)
    if actions is None:
        actions = rng.uniform(-1, 1, (calls, n, 5)).astype(np.float32)
    else:
        calls = actions.shape[0]
    t0 = time.perf_counter()
    for a in actions:
        envs.step(a)
    return calls * n / (time.perf_counter() - t0)


def autoreset_steps_per_s(envs: gym.vector.VectorEnv, actions: np.ndarray) -> float:
    """Env-steps/s over ``actions``; under DISABLED the envs whose episodes ended are reset
    through ``reset_mask`` after each step (inside the timing)."""
    disabled = envs.metadata["autoreset_mode"] == AutoresetMode.DISABLED
    t0 = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = envs.step(a)
        if disabled:
            ended = terminated | truncated
            if ended.any():
                envs.reset(options={"reset_mask": ended})
    return actions.shape[0] * envs.num_envs / (time.perf_counter() - t0)


def autoreset_table(env_steps: int, rng: np.random.Generator, repeats: int = 5) -> None:
    """Each mode's steps/s at N = 16 with 20-step episodes: medians of ``repeats``
    interleaved rounds, and the median over rounds of each mode's rate over NEXT_STEP's."""
    modes = list(AutoresetMode)
    envs = {m: gym.make_vec(ENV_ID, num_envs=16, vectorization_mode="vector_entry_point",
                            autoreset_mode=m, max_episode_steps=20) for m in modes}  # fmt: skip
    actions = rng.uniform(-1, 1, (max(40, env_steps // 16), 16, 5)).astype(np.float32)
    for e in envs.values():
        e.reset(seed=0)
        autoreset_steps_per_s(e, actions[:40])  # warm-up, episode ends included
    rates: dict[AutoresetMode, list[float]] = {m: [] for m in modes}
    for _ in range(repeats):
        for m in modes:
            rates[m].append(autoreset_steps_per_s(envs[m], actions))
    print("\n| autoreset mode (N = 16, 20-step episodes) | steps/s | / NEXT_STEP |")
    print("| --- | ---: | ---: |")
    for m in modes:
        ratio = float(np.median(np.divide(rates[m], rates[AutoresetMode.NEXT_STEP])))
        print(f"| {m.name} | {np.median(rates[m]):.0f} | {ratio:.2f}x |")
    print(
        f"target: every mode >= {TARGET_AUTORESET}x NEXT_STEP (medians of {repeats} "
        "interleaved repeats)"
    )
    for e in envs.values():
        e.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--env-steps", type=int, default=6000, help="env-steps per measure")
    parser.add_argument("--memory-steps", type=int, default=100_000)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    threads = min(2, numba.config.NUMBA_NUM_THREADS)
    print(
        "| N | native, 1 thread | native, 2 threads | sync | native 2 thr / sync "
        "| 2 thr / 1 thr |\n| ---: | ---: | ---: | ---: | ---: | ---: |"
    )
    ceiling = alone = float("nan")  # at N = 16, below
    for n in (1, 4, 16, 64):
        native = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point")
        sync = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="sync")
        native.reset(seed=0)
        sync.reset(seed=0)
        steps_per_s(native, 200, rng)  # warm-up
        steps_per_s(sync, 200, rng)
        speeds = {}
        for _ in range(2):  # two interleaved rounds, best of each
            for k in (1, threads):
                numba.set_num_threads(k)
                speeds[k] = max(speeds.get(k, 0.0), steps_per_s(native, args.env_steps, rng))
            speeds["sync"] = max(speeds.get("sync", 0.0), steps_per_s(sync, args.env_steps, rng))
        numba.set_num_threads(threads)
        if n == 16:  # no thread outruns one thread alone: the ratio's ceiling
            ceiling = threads * speeds[1] / speeds["sync"]
            alone = speeds[1] / speeds["sync"]
        print(
            f"| {n} | {speeds[1]:.0f} | {speeds[threads]:.0f} | {speeds['sync']:.0f} | "
            f"{speeds[threads] / speeds['sync']:.2f}x | {speeds[threads] / speeds[1]:.2f}x |"
        )
        native.close()
        sync.close()
    print(
        f"\ntargets: >= {TARGET_VS_SYNC}x sync at N = 16 (goal >= {GOAL_VS_SYNC}x); "
        f">= {TARGET_THREADS}x from 1 to 2 threads for N >= 16"
    )
    print(
        f"ceiling of native N = 16 on {threads} threads / sync, were {threads} threads "
        f"{threads}x one: {ceiling:.2f}x; the {GOAL_VS_SYNC}x goal needs native on 1 thread at "
        f"{GOAL_VS_SYNC / threads:.2f}x sync or more (here {alone:.2f}x)"
    )
    scenario, flat_actions, lifts = env_lifts(ENV_ID, 6400)
    native = gym.make_vec(ENV_ID, num_envs=16, vectorization_mode="vector_entry_point")
    native.reset(seed=0)
    batches = flat_actions.reshape(-1, 16, 5)
    steps_per_s(native, 0, rng, batches[:20])  # warm-up
    engine_cycles_per_s(scenario, lifts[:500])
    ratios = []
    for _ in range(3):  # interleaved rounds, median ratio
        numba.set_num_threads(1)
        engine = engine_cycles_per_s(scenario, lifts)
        numba.set_num_threads(threads)
        ratios.append(steps_per_s(native, 0, rng, batches) / engine)
    print(
        f"native N = 16 on {threads} threads / the engine on 1 core ({scenario.name}, the "
        f"same lifts): {sorted(ratios)[1]:.2f}x (target >= {TARGET_VS_ENGINE}x)"
    )
    native.close()
    autoreset_table(args.env_steps, rng)
    native = gym.make_vec(ENV_ID, num_envs=16, vectorization_mode="vector_entry_point")
    native.reset(seed=0)
    steps_per_s(native, 2000, rng)
    before = rss_mib()
    steps_per_s(native, args.memory_steps, rng)
    print(
        f"resident memory, native N = 16, before / after {args.memory_steps:,} env-steps: "
        f"{before:.0f} / {rss_mib():.0f} MiB"
    )


if __name__ == "__main__":
    main()
