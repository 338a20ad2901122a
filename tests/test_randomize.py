"""Rules drawn per episode (the envs' ``randomize`` option)."""

import dataclasses

import gymnasium as gym
import numpy as np
import pytest
import yaml
from gymnasium.vector import AutoresetMode
from helpers import run_staggered, same

from seg_env import ENV_IDS
from seg_env.envs.env import VibratoryBedEnv
from seg_env.envs.randomize import parse_randomize

RANDOMIZE = {
    "dynamics": {
        "restitution": {"uniform": [0.3, 0.7]},
        "fall": {"choice": ["rigid", "unzip", "synchronous_drop"]},
        "quiet_substeps": {"uniform": [2, 4]},
        "angle_of_repose": {"fixed": 30.0},
    },
    "profile": {"edge_ratio": {"uniform": [0.2, 0.6]}, "shape": {"choice": ["wall_layer",
                                                                          "parabolic"]}},
}  # fmt: skip


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_randomized_native_vector_env_equals_sync(env_id, mode):
    kwargs = {"max_episode_steps": 5, "randomize": RANDOMIZE}
    native = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point",
                          autoreset_mode=mode, **kwargs)  # fmt: skip
    sync = gym.make_vec(env_id, num_envs=3, vectorization_mode="sync",
                        vector_kwargs={"autoreset_mode": mode}, **kwargs)  # fmt: skip
    a, b = run_staggered(native, 18), run_staggered(sync, 18)
    assert "randomized" in a[0][1] and a[0][1]["_randomized"].all()
    resets = [out for out in a[1:] if len(out) == 5 and "randomized" in out[4]]
    assert resets and not all(r[4]["_randomized"].all() for r in resets), "autoresets drew"
    for k, (x, y) in enumerate(zip(a, b, strict=True)):
        assert same(x, y), f"output {k} differs"


def test_the_draws_leave_the_start_bed_and_apply_to_the_rules():
    plain = VibratoryBedEnv()
    randomized = VibratoryBedEnv(randomize=RANDOMIZE)
    for seed in (0, 1, 2):
        obs, info = randomized.reset(seed=seed)
        assert np.array_equal(obs, plain.reset(seed=seed)[0])
        assert "randomized" not in plain.reset(seed=seed)[1]
        drawn = info["randomized"]
        dynamics, profile = randomized.beds.rules(0)
        assert dynamics.fall == drawn["dynamics"]["fall"] and dynamics.angle_of_repose == 30.0
        assert dynamics.restitution == drawn["dynamics"]["restitution"]
        assert 0.3 <= dynamics.restitution < 0.7 and dynamics.quiet_substeps in (2, 3, 4)
        assert profile.edge_ratio == drawn["profile"]["edge_ratio"]
        assert "randomized" not in randomized.step(np.zeros(5, np.float32))[4]
    assert randomized.reset(seed=7)[1] == randomized.reset(seed=7)[1]
    draws = {randomized.reset(seed=s)[1]["randomized"]["dynamics"]["restitution"]
             for s in range(6)}  # fmt: skip
    assert len(draws) == 6
    first = randomized.reset(seed=3)[1]["randomized"]
    assert randomized.reset()[1]["randomized"] != first  # seed=None continues the generator


def test_a_yaml_file_is_read(tmp_path):
    path = tmp_path / "r.yaml"
    path.write_text(yaml.safe_dump(RANDOMIZE))
    assert parse_randomize(str(path)) == parse_randomize(RANDOMIZE)


@pytest.mark.parametrize(
    ("spec", "named"),
    [
        ({"material": {}}, "sections"),
        ({"dynamics": {"stickiness": {"fixed": 1}}}, "dynamics.stickiness"),
        ({"profile": {"amplitude": {"fixed": 3}}}, "profile.amplitude"),
        ({"dynamics": {"restitution": {"normal": [0, 1]}}}, "dynamics.restitution"),
        ({"dynamics": {"restitution": {"uniform": [0.7, 0.3]}}}, "empty range"),
        ({"dynamics": {"restitution": {"uniform": [0.5]}}}, "restitution.uniform"),
        ({"dynamics": {"fall": {"choice": []}}}, "fall.choice"),
        ({"dynamics": {"restitution": {"uniform": [0.5, 1.5]}}}, "dynamics.restitution"),
        ({"dynamics": {"fall": {"choice": ["rigid", "sideways"]}}}, "dynamics.fall"),
        ({"profile": {"edge_ratio": {"fixed": -1}}}, "profile.edge_ratio"),
        ({"dynamics": {"quiet_substeps": {"uniform": [1.5, 3]}}}, "whole numbers"),
        ("no/such/file.yaml", "randomize"),
    ],
)  # fmt: skip
def test_a_bad_distribution_is_a_value_error_that_names_it(spec, named):
    with pytest.raises(ValueError, match=named):
        VibratoryBedEnv(randomize=spec)


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_the_draws_in_the_observation_vector_equals_sync(mode):
    from seg_env.envs.randomize import ObserveRandomized, VectorObserveRandomized

    kwargs = {"max_episode_steps": 5, "randomize": RANDOMIZE}
    native = VectorObserveRandomized(gym.make_vec(
        ENV_IDS[0], num_envs=3, vectorization_mode="vector_entry_point", autoreset_mode=mode,
        **kwargs))  # fmt: skip
    sync = gym.make_vec(ENV_IDS[0], num_envs=3, vectorization_mode="sync",
                        vector_kwargs={"autoreset_mode": mode}, wrappers=[ObserveRandomized],
                        **kwargs)  # fmt: skip
    assert native.single_observation_space == sync.single_observation_space
    a, b = run_staggered(native, 18), run_staggered(sync, 18)
    for k, (x, y) in enumerate(zip(a, b, strict=True)):
        assert same(x, y), f"output {k} differs"
    env = ObserveRandomized(VibratoryBedEnv(randomize=RANDOMIZE))
    obs, info = env.reset(seed=4)
    context = obs[-5:]  # by name: fall, quiet_substeps, restitution; edge_ratio, shape
    assert obs.shape == env.observation_space.shape and env.observation_space.contains(obs)
    drawn = info["randomized"]
    assert context[2] == np.float32((drawn["dynamics"]["restitution"] - 0.3) / 0.4)
    assert context[0] == ["rigid", "unzip", "synchronous_drop"].index(drawn["dynamics"]["fall"]) / 2
    with pytest.raises(ValueError, match="randomize"):
        ObserveRandomized(VibratoryBedEnv())


def test_choices_take_the_fields_type_and_empty_sections_must_be_mappings():
    spec = {"dynamics": {"restitution": {"choice": [0, 0.5]}, "quiet_substeps": {"fixed": 2}}}
    envs = gym.make_vec(ENV_IDS[0], num_envs=3, vectorization_mode="vector_entry_point",
                        randomize=spec)  # fmt: skip
    _, info = envs.reset(seed=0)
    drawn = info["randomized"]["dynamics"]
    assert drawn["restitution"].dtype == np.float64 and drawn["quiet_substeps"].dtype == np.int64
    rules = [envs.unwrapped.beds.rules(i)[0].restitution for i in range(3)]
    assert drawn["restitution"].tolist() == rules
    with pytest.raises(ValueError, match="randomize.dynamics"):
        parse_randomize({"dynamics": 0})
    assert parse_randomize({"dynamics": None}).distributions == ()


def test_a_saved_state_carries_the_draws_generator_and_tells_its_rules():
    """``get_state`` saves the ``randomize`` draws' generator: after ``set_state`` the next
    unseeded reset draws what it would have; a reset from a saved state reports the restored
    rules as ``info["randomized"]``, so ``ObserveRandomized`` shows them. The native vector
    env's ``get_state(i)`` and ``reset_one(i, options={"state": ...})`` do the same."""
    from seg_env.envs.randomize import ObserveRandomized

    env = ObserveRandomized(VibratoryBedEnv(randomize=RANDOMIZE))
    first_obs, first = env.reset(seed=11)
    saved = env.unwrapped.get_state()
    after = [env.reset()[1]["randomized"] for _ in range(2)]
    env.unwrapped.set_state(saved)
    assert [env.reset()[1]["randomized"] for _ in range(2)] == after  # not a third draw
    assert after[0] != first["randomized"]
    obs, info = env.reset(options={"state": saved})
    assert info["randomized"] == first["randomized"]
    assert np.array_equal(obs, first_obs)  # the bed and the context of the saved episode
    venv = gym.make_vec(ENV_IDS[0], num_envs=2, vectorization_mode="vector_entry_point",
                        randomize=RANDOMIZE).unwrapped  # fmt: skip
    venv.reset(seed=[11, 12])
    state = venv.get_state(0)
    assert state["rules_rng"] == saved["rules_rng"]  # env 0 seeded 11, as the single env
    _, info = venv.reset_one(1, options={"state": state})
    assert info["randomized"] == first["randomized"]
    assert venv.reset_one(1)[1]["randomized"] == after[0]
    plain = VibratoryBedEnv()
    plain.reset(seed=0)
    with pytest.raises(ValueError, match="fall"):  # a rule outside the choices: named
        env.reset(
            options={
                "state": {
                    **plain.get_state(),
                    "rules": (
                        plain.beds.rules(0)[0].__class__(fall="lowest_first"),
                        plain.beds.rules(0)[1],
                    ),
                }
            }
        )


def test_forks_with_new_streams_draw_reproducible_rules_and_bad_states_are_named():
    """``fork(keep_stream=False)`` seeds each copy's draws from its new stream, whatever the
    state holds (a state saved before the first reset has no generator): two identical forks
    draw the same rules, and ``stream_key`` gives every copy the same ones. A ``rules_rng``
    that is not a PCG64 state, or a restored uniform value outside its range, is a ValueError
    that names it."""
    from seg_env.envs.randomize import ObserveRandomized

    venv = gym.make_vec(ENV_IDS[0], num_envs=3, vectorization_mode="vector_entry_point",
                        randomize=RANDOMIZE).unwrapped  # fmt: skip
    fresh = venv.get_state(0)  # before any reset: no draws' generator yet
    assert fresh["rules_rng"] is None

    def draws(**kwargs):
        venv.fork(fresh, [0, 1, 2], keep_stream=False, **kwargs)
        return [venv.reset_one(i)[1]["randomized"] for i in range(3)]

    first = draws()
    assert draws() == first and first[0] != first[1]
    shared = draws(stream_key=5)
    assert shared[0] == shared[1] == shared[2]
    with pytest.raises(ValueError, match="rules_rng"):
        venv.set_state(0, {**fresh, "rules_rng": {"bit_generator": "MT19937"}})
    env = ObserveRandomized(VibratoryBedEnv(randomize=RANDOMIZE))
    env.reset(seed=2)
    state = env.unwrapped.get_state()
    dynamics, profile = state["rules"]
    off = dataclasses.replace(dynamics, restitution=0.9)  # outside [0.3, 0.7]
    with pytest.raises(ValueError, match="restitution"):
        env.reset(options={"state": {**state, "rules": (off, profile)}})
