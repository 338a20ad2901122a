"""PPO training throughput on the batched VectorEnv (`make bench`).

Timesteps/s of SB3's PPO with the default MLP on VibratoryMixing-v1 (16 envs, the zoo config
of configs/agents/ppo.yml), and the share of the wall time spent stepping the envs: the native
vector env's own step, and SB3's adapter around it; and how much faster the envs' step would
have to be for the goal's share, the rest of PPO's time as it is.
"""

from __future__ import annotations

import argparse
import time

from seg_env.agents.ppo import load_hyperparams, make_vec, sb3_kwargs

ENV_ID = "seg_env/VibratoryMixing-v1"
TARGET = 1000  # timesteps/s on CPU
GOAL_SHARE = 0.35  # the envs' share of the wall time


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--timesteps", type=int, default=16_384)
    args = parser.parse_args()
    from stable_baselines3 import PPO

    hyper = load_hyperparams(ENV_ID)
    vec = make_vec(ENV_ID, int(hyper["n_envs"]), dict(hyper.get("env_kwargs", {})))
    stepping = [0.0]
    step_wait = vec.step_wait

    def timed_step_wait():
        t0 = time.perf_counter()
        out = step_wait()
        stepping[0] += time.perf_counter() - t0
        return out

    vec.step_wait = timed_step_wait
    cycling = [0.0]  # of which the native vector env's own step (the engine and the task)
    advance = vec.venv.advance

    def timed_advance(*args, **kwargs):
        t0 = time.perf_counter()
        out = advance(*args, **kwargs)
        cycling[0] += time.perf_counter() - t0
        return out

    vec.venv.advance = timed_advance
    model = PPO(hyper["policy"], vec, seed=0, device="cpu", verbose=0, **sb3_kwargs(hyper))
    model.learn(total_timesteps=2048)  # warm-up: kernels, torch
    stepping[0] = cycling[0] = 0.0
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.timesteps, reset_num_timesteps=True)
    wall = time.perf_counter() - t0
    print("| measure | value | target |\n| --- | ---: | --- |")
    print(
        f"| PPO timesteps/s (MlpPolicy, {hyper['n_envs']} envs, CPU) | "
        f"{args.timesteps / wall:.0f} | >= {TARGET} |"
    )
    share = stepping[0] / wall
    print(f"| share of wall time stepping the envs | {share:.0%} | <= {GOAL_SHARE:.0%} (goal) |")
    print(
        f"| of which the native vector env's step (engine, task, observations) | "
        f"{cycling[0] / wall:.0%} |  |"
    )
    print(
        f"| of which SB3's adapter (per-env infos, resets at episode ends) | "
        f"{(stepping[0] - cycling[0]) / wall:.0%} |  |"
    )
    # the rest of the wall time (the learner's updates, the policy's forward passes in the
    # rollouts, the buffer) does not depend on the envs: the goal's share needs the envs' time
    # cut from share / (1 - share) of it to goal / (1 - goal)
    speedup = (share / (1 - share)) / (GOAL_SHARE / (1 - GOAL_SHARE))
    print(f"| the env step speed-up the goal's share needs (the rest as it is) | "
          f"{f'{speedup:.1f}x' if share > GOAL_SHARE else 'none: met'} |  |")  # fmt: skip


if __name__ == "__main__":
    main()
