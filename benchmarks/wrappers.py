"""The vector disturbance wrappers' cost as a share of a vector step (seg_env.envs.disturbances).

The native vector env of VibratoryMixing-v1 at N = 16 (``features`` observations; ``surface``
for the dropped columns), random actions, no time limit. For each vector wrapper,
``--repeats`` interleaved rounds of (unwrapped steps/s, wrapped steps/s), each over
``--steps`` vector steps on its own pair of envs; the overhead is the median over rounds of
unwrapped / wrapped - 1. The unwrapped env is stepped with the actions the wrapped one
applies (the lag's shifted actions, the stuck zone's, the gain's scaled ones), so that both
run the same beds and the same work (checked at the end: their beds are equal). As a check
that does not drown in the step's own spread, the wrapper alone: its step on a replay env
that returns one recorded step at no cost (µs per vector step, median of the rounds), as a
share of the median unwrapped step. Target: each wrapper costs at most 10 % of a vector step.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numba
import numpy as np
from gymnasium.vector import VectorEnv

import seg_env  # noqa: F401
from seg_env.envs.disturbances import (
    VectorActionLag,
    VectorDropColumns,
    VectorLiftGain,
    VectorObservationDelay,
    VectorObservationNoise,
    VectorStuckZone,
)

ENV_ID = "seg_env/VibratoryMixing-v1"
N_ENVS = 16
TARGET = 0.10  # at most 10 % of a vector step

LAG = 3


def lagged(stream: np.ndarray) -> np.ndarray:
    """What ``VectorActionLag(lag=LAG)`` applies for the action stream of one episode."""
    return np.concatenate([np.repeat(stream[:1], LAG, axis=0), stream[:-LAG]]).astype(np.float64)


def stuck(stream: np.ndarray) -> np.ndarray:
    out = stream.astype(np.float64)
    out[..., 2] = 0.5
    return out


def identity(stream: np.ndarray) -> np.ndarray:
    return stream


#: name: (the wrapper, the observation mode, the actions it applies for an action stream)
WRAPPERS: dict[str, tuple[Callable[[VectorEnv], VectorEnv], str, Callable]] = {
    "VectorObservationNoise(std=0.05)": (
        lambda e: VectorObservationNoise(e, 0.05), "features", identity),
    "VectorObservationDelay(delay=3)": (
        lambda e: VectorObservationDelay(e, 3), "features", identity),
    f"VectorActionLag(lag={LAG})": (lambda e: VectorActionLag(e, LAG), "features", lagged),
    "VectorStuckZone(zone=2, value=0.5)": (
        lambda e: VectorStuckZone(e, 2, 0.5), "features", stuck),
    "VectorLiftGain(gain=0.7)": (
        lambda e: VectorLiftGain(e, 0.7), "features",
        lambda a: -1.0 + 0.7 * (a.astype(np.float64) + 1.0)),
    "VectorDropColumns(n=5, resample='step')": (
        lambda e: VectorDropColumns(e, n=5, resample="step"), "surface", identity),
}  # fmt: skip


class Replay(VectorEnv):
    """A vector env with ``env``'s spaces and metadata that returns one recorded reset and
    one recorded step (no episode end) at no cost: what a wrapper costs on its own."""

    def __init__(self, env: Any, actions: np.ndarray) -> None:
        self.num_envs = env.num_envs
        self.metadata = env.metadata
        self.single_observation_space = env.single_observation_space
        self.single_action_space = env.single_action_space
        self.observation_space = env.observation_space
        self.action_space = env.action_space
        self._obs_mode = env.unwrapped.obs_mode
        self._reset = env.reset(seed=0)
        self._step = env.step(actions)

    @property
    def obs_mode(self) -> str:
        return self._obs_mode

    def reset(self, *, seed: Any = None, options: Any = None) -> tuple:
        return self._reset

    def step(self, actions: Any) -> tuple:
        return self._step


def steps_per_s(envs: VectorEnv, actions: np.ndarray) -> float:
    """Vector steps per second over ``actions`` (one vector step each)."""
    t0 = time.perf_counter()
    for a in actions:
        envs.step(a)
    return actions.shape[0] / (time.perf_counter() - t0)


def native(obs: str) -> VectorEnv:
    return gym.make_vec(ENV_ID, num_envs=N_ENVS, vectorization_mode="vector_entry_point", obs=obs,
                        max_episode_steps=None)  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=40, help="vector steps per measure")
    parser.add_argument("--repeats", type=int, default=5, help="interleaved rounds")
    parser.add_argument("--threads", type=int, default=None,
                        help="numba threads (default: numba's)")  # fmt: skip
    args = parser.parse_args()
    if args.threads is not None:
        numba.set_num_threads(args.threads)
    rng = np.random.default_rng(0)
    warm = 5
    # one episode's action stream: the warm-up, then each repeat's steps
    stream = rng.uniform(-1, 1, (warm + args.repeats * args.steps, N_ENVS, 5)).astype(np.float32)
    pairs = {}
    for name, (wrap, obs, applies) in WRAPPERS.items():
        base, wrapped = native(obs), wrap(native(obs))
        base.reset(seed=0)
        wrapped.reset(seed=0)
        applied = applies(stream)
        steps_per_s(base, applied[:warm])  # warm-up
        steps_per_s(wrapped, stream[:warm])
        replay = Replay(native(obs), stream[0])
        alone = wrap(replay)
        alone.reset(seed=0)
        pairs[name] = (base, wrapped, replay, alone, applied)
    rates: dict[str, list[tuple[float, float]]] = {name: [] for name in WRAPPERS}
    alone_us: dict[str, list[float]] = {name: [] for name in WRAPPERS}
    many = np.repeat(stream[:1], 2000, axis=0)
    for r in range(args.repeats):
        at = slice(warm + r * args.steps, warm + (r + 1) * args.steps)
        for name, (base, wrapped, replay, alone, applied) in pairs.items():
            rates[name].append((steps_per_s(base, applied[at]), steps_per_s(wrapped, stream[at])))
            cost = 1 / steps_per_s(alone, many) - 1 / steps_per_s(replay, many)
            alone_us[name].append(cost * 1e6)
    for name, (base, wrapped, *_) in pairs.items():
        same = np.array_equal(base.unwrapped.beds.state["owner"],
                              wrapped.unwrapped.beds.state["owner"])  # fmt: skip
        assert same, f"{name}: the wrapped env ran other beds than the unwrapped one"
    print(f"N = {N_ENVS}, {ENV_ID}, {args.steps} vector steps per measure, median of "
          f"{args.repeats} interleaved repeats, {numba.get_num_threads()} numba "
          "thread(s)\n")  # fmt: skip
    print("| wrapper (obs) | unwrapped steps/s | wrapped steps/s | overhead | wrapper alone, "
          "µs/step | alone / a step | at most 10 % |")  # fmt: skip
    print("| --- | ---: | ---: | ---: | ---: | ---: | --- |")
    for name, (_, obs, _) in WRAPPERS.items():
        pairs_ = np.array(rates[name])
        overhead = float(np.median(pairs_[:, 0] / pairs_[:, 1] - 1))
        step_us = 1e6 / float(np.median(pairs_[:, 0]))
        alone = float(np.median(alone_us[name]))
        verdict = "yes" if max(overhead, alone / step_us) <= TARGET else "no"
        print(f"| {name} ({obs}) | {np.median(pairs_[:, 0]) * N_ENVS:.0f} | "
              f"{np.median(pairs_[:, 1]) * N_ENVS:.0f} | {overhead:+.1%} | {alone:.0f} | "
              f"{alone / step_us:.2%} | {verdict} |")  # fmt: skip
    print(f"\nsteps/s are env-steps (vector steps x {N_ENVS}); overhead: unwrapped / wrapped - 1, "
          "the median over repeats (its spread is the step's own); target: at most "
          f"{TARGET:.0%} of a vector step")  # fmt: skip
    for base, wrapped, *_ in pairs.values():
        base.close()
        wrapped.close()


if __name__ == "__main__":
    main()
