"""The harness's recorded trajectories: what a single env replays from the stored seed."""

import gymnasium as gym
import numpy as np

from seg_env.agents import harness
from seg_env.agents.schedules import make_schedule
from seg_env.envs.env import VibratoryBedEnv
from seg_env.envs.registry import ENV_IDS, env_kwargs_of


def test_a_recorded_episode_replays_bit_for_bit_in_a_single_env():
    env_id = ENV_IDS[0]
    kwargs = env_kwargs_of(env_id)
    policy = make_schedule("random", VibratoryBedEnv(**kwargs))
    first, second = harness.run_policy(policy, "random", kwargs, [10000, 10001], 12,
                                       record=[10001])  # fmt: skip
    assert first.trajectory is None
    t = second.trajectory
    assert t["observations"].shape[0] == t["actions"].shape[0] + 1 == 13
    assert len(t["infos"]) == 13 and t["truncations"][-1] and not t["truncations"][:-1].any()
    assert float(np.sum(t["rewards"])) == second.episode_return
    env = gym.make(env_id, max_episode_steps=12)
    obs, info = env.reset(seed=10001)
    assert np.array_equal(obs, t["observations"][0]) and info == t["infos"][0]
    lifts = env.unwrapped.beds.lifts_of(t["actions"])[0]
    assert np.array_equal(lifts, t["lifts"])
    for k, action in enumerate(t["actions"]):
        obs, reward, terminated, truncated, info = env.step(action)
        assert np.array_equal(obs, t["observations"][k + 1]) and reward == t["rewards"][k]
        assert info == t["infos"][k + 1] and truncated == t["truncations"][k]


def test_the_recorded_lifts_are_those_applied_after_an_actuator_disturbance():
    from seg_env.agents.schedules import make_schedule

    env_id = ENV_IDS[0]
    kwargs = env_kwargs_of(env_id)
    policy = make_schedule("uniform", VibratoryBedEnv(**kwargs))
    (plain,) = harness.run_policy(policy, "uniform", kwargs, [10000], 3, record=[10000])
    (weak,) = harness.run_policy(policy, "uniform", kwargs, [10000], 3, record=[10000],
                                 disturbances=[{"kind": "lift_gain", "gain": 0.3}])  # fmt: skip
    assert weak.energy < plain.energy
    assert weak.trajectory["lifts"].sum() < plain.trajectory["lifts"].sum()
