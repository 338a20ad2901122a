"""Rule parameters per lattice: every lattice of a batch may have its own dynamics and lift
profile, and then gives what a single env with those rules gives."""

import gymnasium as gym
import numpy as np
import pytest

from seg_env import ENV_IDS
from seg_env.envs.vector import VibratoryBedVectorEnv

#: each lattice's rules: the scenario's, another fall and restitution, another profile
RULES = [
    (None, None),
    ({"fall": "unzip", "restitution": 0.25}, None),
    ({"angle_of_repose": 40.0, "intruder_lag": 0.5, "quiet_substeps": 2},
     {"shape": "parabolic", "edge_ratio": 0.6}),
    ({"fall": "synchronous_drop", "friction": 0.2}, {"shape": "uniform"}),
]  # fmt: skip


def play(envs, actions, seed):
    out = [envs.reset(seed=seed)[0]]
    for a in actions:
        out.append(envs.step(a)[:4])
    return out


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_a_batch_of_different_rules_equals_single_envs_with_those_rules(env_id):
    """Across episode ends: the rules stay with their env through its resets."""
    n, steps = len(RULES), 16
    actions = np.random.default_rng(3).uniform(-1, 1, (steps, n, 5)).astype(np.float32)
    native = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point",
                          max_episode_steps=6)  # fmt: skip
    sync = gym.make_vec(env_id, num_envs=n, vectorization_mode="sync", max_episode_steps=6)
    for i, (dynamics, profile) in enumerate(RULES):
        native.unwrapped.set_rules(i, dynamics, profile)
        sync.envs[i].unwrapped.set_rules(dynamics, profile)
    a, b = play(native, actions, seed=11), play(sync, actions, seed=11)
    assert np.array_equal(a[0], b[0])
    for k in range(steps):
        for x, y in zip(a[k + 1], b[k + 1], strict=True):
            assert np.array_equal(x, y), f"step {k}"
    plain = play(gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point",
                              max_episode_steps=6), actions, seed=11)  # fmt: skip
    assert np.array_equal(plain[0], a[0]), "the start beds are the scenario's"
    assert np.array_equal(plain[3][0][0], a[3][0][0]), "lattice 0 kept the scenario's rules"
    assert not all(np.array_equal(plain[3][0][i], a[3][0][i]) for i in range(1, n))


def test_the_rules_differ_where_they_were_set_and_travel_with_a_state():
    vec = VibratoryBedVectorEnv(num_envs=3)
    vec.set_rules(1, {"fall": "unzip"}, {"edge_ratio": 0.8})
    dyn, profile = vec.beds.rules(1)
    assert dyn.fall == "unzip" and profile.edge_ratio == 0.8
    assert (
        vec.beds.rules(0)[0].fall == "rigid" and vec.beds.prm[3].tolist()[1] != vec.beds.prm[3][0]
    )
    assert not np.array_equal(vec.beds.attenuation[1], vec.beds.attenuation[0])
    vec.reset(seed=0)
    assert vec.beds.rules(1)[0].fall == "unzip"  # kept across resets
    vec.fork(vec.get_state(1), [0, 2])
    assert all(vec.beds.rules(i) == vec.beds.rules(1) for i in (0, 2))
    vec.set_rules(0)
    assert vec.beds.rules(0) == (vec.scenario.dynamics, vec.scenario.container.profile)


def test_bad_rules_name_their_field():
    vec = VibratoryBedVectorEnv(num_envs=2)
    with pytest.raises(ValueError, match="dynamics.restitution"):
        vec.set_rules(0, {"restitution": 2.0})
    with pytest.raises(ValueError, match="fall_rule"):
        vec.set_rules(0, {"fall_rule": "rigid"})
    with pytest.raises(ValueError, match="profile"):
        vec.set_rules(0, None, {"edge": 1})
