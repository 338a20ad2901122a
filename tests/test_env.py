"""The Gymnasium environments: registration, checkers, spaces, exact state, rendering."""

import copy
import pickle
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import seg_env
from seg_env import ENV_IDS
from seg_env.engine import batch, cycle, pour
from seg_env.envs import task
from seg_env.envs.env import INFO_KEYS

MIXING, SEPARATION = ENV_IDS


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("obs", ["features", "image", "surface"])
@pytest.mark.parametrize("action", ["continuous", "discrete"])
def test_checkers_pass_without_warnings(env_id, obs, action):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env = gym.make(env_id, obs=obs, action=action)
        check_env(env.unwrapped)
        sb3_check_env(env.unwrapped)
        env.close()
    assert [str(w.message) for w in caught] == []


def test_registration_is_idempotent_and_sets_the_time_limit():
    seg_env.register_envs()
    seg_env.register_envs()
    for env_id in ENV_IDS:
        assert gym.spec(env_id).max_episode_steps == 200


def test_module_prefixed_id_works_in_a_fresh_interpreter():
    code = (
        "import gymnasium as gym; e = gym.make('seg_env:seg_env/VibratorySeparation-v1'); "
        "o, _ = e.reset(seed=0); print(type(e.unwrapped).__name__, o.shape)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300)  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert "VibratoryBedEnv" in out.stdout


def test_spawn_started_workers_find_the_envs():
    envs = gym.make_vec(
        "seg_env:seg_env/VibratoryMixing-v1",
        num_envs=2,
        vectorization_mode="async",
        vector_kwargs={"context": "spawn"},
    )
    obs, _ = envs.reset(seed=[0, 1])
    obs, rewards, *_ = envs.step(np.zeros((2, 5), np.float32))
    envs.close()
    assert obs.shape == (2, 23) and rewards.shape == (2,)


def rollout(env, steps, seed, policy_seed=0):
    rng = np.random.default_rng(policy_seed)
    obs, info = env.reset(seed=seed)
    record = [(obs, 0.0, info)]
    for _ in range(steps):
        action = rng.uniform(-1.2, 1.2, env.action_space.shape).astype(np.float32)
        obs, reward, terminated, truncated, info = env.step(action)
        record.append((obs, reward, info))
        if terminated or truncated:
            obs, info = env.reset()
            record.append((obs, 0.0, info))
    return record


def same_records(a, b) -> bool:
    return len(a) == len(b) and all(
        np.array_equal(x[0], y[0]) and x[1] == y[1] and x[2] == y[2]
        for x, y in zip(a, b, strict=True)
    )


def test_two_instances_with_one_seed_agree_over_200_steps():
    a = rollout(gym.make(MIXING), 200, seed=5)
    b = rollout(gym.make(MIXING), 200, seed=5)
    assert same_records(a, b)
    c = rollout(gym.make(MIXING), 20, seed=6)
    assert not same_records(a[:21], c)


def test_reset_with_a_seed_reproduces_the_start():
    env = gym.make(SEPARATION)
    first, _ = env.reset(seed=11)
    start = env.unwrapped.snapshot()
    for _ in range(5):
        env.step(env.action_space.sample())
    again, _ = env.reset(seed=11)
    assert np.array_equal(first, again)
    assert np.array_equal(start["particle_id"], env.unwrapped.snapshot()["particle_id"])


@pytest.mark.parametrize("how", ["pickle", "deepcopy", "set_state", "reset_option"])
def test_saved_envs_continue_bit_exactly(how):
    env = gym.make(MIXING, obs="surface")
    rollout(env, 7, seed=3)
    if how == "pickle":
        twin = pickle.loads(pickle.dumps(env))
    elif how == "deepcopy":
        twin = copy.deepcopy(env)
    else:
        twin = gym.make(MIXING, obs="surface")
        twin.reset(seed=99)
        if how == "set_state":
            twin.unwrapped.set_state(env.unwrapped.get_state())
        else:
            twin.reset(options={"state": env.unwrapped.get_state()})
            env.reset(options={"state": env.unwrapped.get_state()})  # the same bookkeeping
    actions = np.random.default_rng(1).uniform(-1, 1, (30, 5)).astype(np.float32)
    for a in actions:
        x = env.step(a)
        y = twin.step(a)
        assert np.array_equal(x[0], y[0]) and x[1:4] == y[1:4] and x[4] == y[4]


def test_info_has_the_same_keys_on_every_step():
    for env_id in ENV_IDS:
        env = gym.make(env_id)
        _, info = env.reset(seed=0)
        assert tuple(info) == INFO_KEYS
        for _ in range(10):
            _, reward, _, _, info = env.step(env.action_space.sample())
            assert tuple(info) == INFO_KEYS
            assert reward == pytest.approx(sum(info["rewards"].values()))
            assert info["n_intruders"] == (16 if env_id == MIXING else 4)


def test_single_env_info_is_the_vector_info_of_its_row():
    """The single env's step builds its info from scalars (``task.info_row``); it must be
    ``info_of`` of the arrays the vector env returns, values and Python types alike."""
    for env_id in ENV_IDS:
        env = gym.make(env_id)
        env.reset(seed=3)
        beds = env.unwrapped.beds
        rng = np.random.default_rng(3)
        for _ in range(12):
            terms, _ = beds.step(rng.uniform(-1, 1, (1, beds.params.n_zones)))
            fast = beds.info(0, terms)
            slow = task.info_of(beds.infos(terms), 0)
            assert tuple(fast) == tuple(slow) and tuple(fast["rewards"]) == tuple(slow["rewards"])
            pairs = [(fast[k], slow[k]) for k in INFO_KEYS if k != "rewards"]
            pairs += [(fast["rewards"][k], slow["rewards"][k]) for k in slow["rewards"]]
            assert all(type(a) is type(b) for a, b in pairs)
            assert all(a == b or (a != a and b != b) for a, b in pairs)  # nan == nan here


@pytest.mark.parametrize(
    "action",
    [
        np.zeros(4, np.float32),
        np.zeros((5, 1), np.float32),
        np.array([0, 0, np.nan, 0, 0], np.float32),
        np.array([0, np.inf, 0, 0, 0], np.float32),
        np.array(["a"] * 5),
        "up",
    ],
)
def test_bad_actions_are_value_errors(action):
    env = gym.make(MIXING).unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(action)


def test_out_of_range_actions_are_clipped_and_flagged():
    env = gym.make(MIXING).unwrapped
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.full(5, 3.0, np.float32))
    assert info["action_clipped"]
    lift, clipped = env.lift_from_action(np.full(5, 3.0))
    assert clipped and np.array_equal(lift, env.lift_from_action(np.ones(5))[0])
    _, _, _, _, info = env.step(np.zeros(5, np.float32))
    assert not info["action_clipped"]
    discrete = gym.make(MIXING, action="discrete").unwrapped
    discrete.reset(seed=0)
    assert discrete.step(np.array([9, 0, 0, 0, 0]))[4]["action_clipped"]


def test_lift_profile_follows_the_documented_pipeline():
    env = gym.make(MIXING).unwrapped
    full, _ = env.lift_from_action(np.ones(5))
    attenuation = env.scenario.container.profile.attenuation(env.scenario.container.width)
    assert np.array_equal(full, np.floor(5 * attenuation + 0.5).astype(int))
    low, _ = env.lift_from_action(-np.ones(5))
    assert low.mean() == pytest.approx(env.min_mean_lift, abs=0.5)  # the process keeps running
    sep = gym.make(SEPARATION).unwrapped
    assert sep.lift_from_action(-np.ones(5))[0].max() == 0


def test_mixing_is_a_real_control_problem():
    """The extremes (the least lift allowed, the most everywhere) both lose to a simple
    schedule, a moderate uniform lift, on average over 8 seeds. (On a single seed the least
    lift can win: seed 0 gives -30.7 against -36.9, seed 1 -56.0 against -29.9.)"""

    def episode_return(action, seed):
        env = gym.make(MIXING)
        env.reset(seed=seed)
        total, done = 0.0, False
        while not done:
            _, reward, terminated, truncated, _ = env.step(action)
            total += reward
            done = terminated or truncated
        return total

    def mean_return(level: float) -> float:
        return float(np.mean([episode_return(np.full(5, level, np.float32), s) for s in range(8)]))

    best = mean_return(-0.5)
    assert best > mean_return(-1.0)
    assert best > mean_return(1.0)


def test_separation_terminates_when_all_intruders_are_up():
    env = gym.make(SEPARATION)
    env.reset(seed=0)
    for _ in range(200):
        _, _, terminated, truncated, info = env.step(np.ones(5, np.float32))
        if terminated or truncated:
            break
    assert terminated and info["intruders_at_surface"] == 4


def test_render_modes():
    env = gym.make(MIXING, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    text = gym.make(MIXING, render_mode="ansi")
    text.reset(seed=0)
    assert "#" in text.render() and "A" in text.render()
    human = gym.make(MIXING, render_mode="human")  # SDL's dummy video driver in the tests
    human.reset(seed=0)
    human.step(human.action_space.sample())
    human.close()


def test_record_video_writes_a_video(tmp_path):
    env = gym.wrappers.RecordVideo(
        gym.make(MIXING, render_mode="rgb_array"),
        str(tmp_path / "videos"),
        episode_trigger=lambda e: True,
    )
    env.reset(seed=0)
    for _ in range(5):
        env.step(env.action_space.sample())
    env.close()
    videos = list((tmp_path / "videos").glob("*.mp4"))
    assert videos and videos[0].stat().st_size > 1000


def test_scenario_override_on_reset():
    env = gym.make(SEPARATION)
    env.reset(seed=0, options={"scenario": "fig15_large"})
    assert env.unwrapped.scenario.name == "fig15_large"
    _, _, _, _, info = env.step(np.zeros(5, np.float32))
    assert info["n_intruders"] == 4
    with pytest.raises(ValueError, match="container"):
        env.reset(options={"scenario": "pile_small"})
    with pytest.raises(ValueError, match="options"):
        env.reset(options={"colour": 1})


def test_bad_kwargs_are_value_errors():
    for kwargs, field in [
        ({"n_zones": 0}, "n_zones"),
        ({"max_lift": 11}, "max_lift"),
        ({"obs": "pixels"}, "obs"),
        ({"action": "binary"}, "action"),
        ({"min_mean_lift": 9}, "min_mean_lift"),
        ({"task": "sorting"}, "task"),
    ]:
        with pytest.raises(ValueError, match=field):
            gym.make(MIXING, **kwargs)


def test_kernels_compile_once_per_signature_over_a_rollout():
    for obs in ("features", "image", "surface"):
        for action in ("continuous", "discrete"):
            env = gym.make(MIXING, obs=obs, action=action)
            env.reset(seed=0)
            for _ in range(20):
                env.step(env.action_space.sample())
    kernels = (
        cycle.tap_cycle,
        cycle.settle,
        pour.pour,
        batch.tap_batch,
        task.measure_and_evaluate,  # measure_batch and evaluate, called from it
        task.rewards_into,
        task.lifts_from_actions,
    )
    for kernel in kernels:
        assert len(kernel.signatures) == 1, kernel


def test_info_list_is_info_of_every_row():
    """SB3's adapter hands on ``task.info_list`` (one ``tolist`` per key): it must be
    ``info_of`` of every row, values and Python types alike, object arrays included."""
    venv = gym.make_vec(MIXING, num_envs=3, vectorization_mode="vector_entry_point")
    venv.reset(seed=5)
    rng = np.random.default_rng(5)
    for _ in range(4):
        *_, info = venv.unwrapped.advance(
            rng.uniform(-1, 1, (3, venv.single_action_space.shape[0]))
        )
        info = {**info, "tag": np.array(["a", None, 2], object)}
        fast = task.info_list(info, 3)
        for i, row in enumerate(fast):
            slow = task.info_of(info, i)
            assert row == slow and tuple(row) == tuple(slow)
            pairs = [(row[k], slow[k]) for k in slow if k != "rewards"]
            pairs += [(row["rewards"][k], slow["rewards"][k]) for k in slow["rewards"]]
            assert all(type(a) is type(b) for a, b in pairs)
    venv.close()
