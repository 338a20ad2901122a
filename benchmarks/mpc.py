"""The mpc planner's decision time (`make bench`): one decision at K = 32 candidates and a
horizon of H = 10 cycles, for one env of each task, on this machine's 2 cores (numba threads
2). Each decision forks the env's state into K lattices and steps them H times in batched
calls; the median over the first 20 decisions of an episode (seed 10000) is reported, after
one warm-up decision. Target: at most 100 ms.
"""

from __future__ import annotations

import time

import numba
import numpy as np

from seg_env.agents.mpc import MPC
from seg_env.envs.vector import VibratoryBedVectorEnv

TARGET_MS = 100.0
DECISIONS = 20


def decision_ms(task: str, k: int = 32, horizon: int = 10) -> tuple[float, float]:
    venv = VibratoryBedVectorEnv(num_envs=1, max_episode_steps=200, task=task)
    venv.reset(seed=10_000)
    planner = MPC(task, k=k, horizon=horizon)
    live = np.ones(1, bool)
    planner.plan(venv, live)  # warm-up: the planner's env, the kernels' first calls
    times = []
    for _ in range(DECISIONS):
        t0 = time.perf_counter()
        actions = planner.plan(venv, live)
        times.append((time.perf_counter() - t0) * 1000)
        _, _, terminated, truncated, _ = venv.step(actions)
        if terminated[0] or truncated[0]:
            venv.reset(seed=10_001)
    planner.close()
    return float(np.median(times)), float(np.max(times))


def main() -> None:
    print(f"mpc decision time, K = 32, H = 10, numba threads {numba.get_num_threads()}, "
          f"median (max) over {DECISIONS} decisions\n")  # fmt: skip
    print("| task | decision (ms) | max (ms) | target |")
    print("| --- | ---: | ---: | --- |")
    for task in ("mixing", "separation"):
        median, worst = decision_ms(task)
        verdict = "met" if median <= TARGET_MS else "NOT met"
        print(f"| {task} | {median:.0f} | {worst:.0f} | <= {TARGET_MS:.0f}: {verdict} |")


if __name__ == "__main__":
    main()
