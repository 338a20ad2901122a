"""The native batched VectorEnv and the SB3 adapter: the same numbers as the plain ones."""

import subprocess
import sys

import gymnasium as gym
import numba
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from helpers import run_staggered, same
from stable_baselines3.common.vec_env import DummyVecEnv, VecCheckNan, VecMonitor, VecNormalize

from seg_env import ENV_IDS
from seg_env.agents.sb3 import SB3VecEnv
from seg_env.envs.vector import VibratoryBedVectorEnv

MIXING, SEPARATION = ENV_IDS


def run(envs, steps, seed=7, n_zones=5, action="continuous"):
    rng = np.random.default_rng(seed)
    out = [envs.reset(seed=seed)]
    for _ in range(steps):
        if action == "continuous":
            actions = rng.uniform(-1.1, 1.1, (envs.num_envs, n_zones)).astype(np.float32)
        else:
            actions = rng.integers(0, 7, (envs.num_envs, n_zones))
        out.append(envs.step(actions))
    envs.close()
    return out


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("obs", ["features", "image", "surface"])
@pytest.mark.parametrize("action", ["continuous", "discrete"])
def test_native_equals_sync_across_episode_ends(env_id, obs, action):
    kwargs = {"max_episode_steps": 9, "obs": obs, "action": action}
    native = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point", **kwargs)
    assert isinstance(native.unwrapped, VibratoryBedVectorEnv)
    sync = gym.make_vec(env_id, num_envs=3, vectorization_mode="sync", **kwargs)
    a, b = run(native, 25, action=action), run(sync, 25, action=action)
    assert sum(bool(np.any(step[3])) for step in a[1:]) >= 2, "episodes must end in the run"
    for k, (x, y) in enumerate(zip(a, b, strict=True)):
        assert same(x, y), f"step {k} differs"


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("mode", list(AutoresetMode))
def test_each_autoreset_mode_equals_sync(env_id, mode):
    kwargs = {"max_episode_steps": 9}
    native = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point",
                          autoreset_mode=mode, **kwargs)  # fmt: skip
    assert native.metadata["autoreset_mode"] == mode
    sync = gym.make_vec(env_id, num_envs=3, vectorization_mode="sync",
                        vector_kwargs={"autoreset_mode": mode}, **kwargs)  # fmt: skip
    a, b = run_staggered(native, 25), run_staggered(sync, 25)
    ends = [step[3] for step in a[1:] if len(step) == 5 and step[3].any()]
    assert len(ends) >= 4 and not all(e.all() for e in ends), "staggered ends in the run"
    if mode == AutoresetMode.SAME_STEP:
        assert any("final_obs" in step[4] for step in a[1:] if len(step) == 5)
    for k, (x, y) in enumerate(zip(a, b, strict=True)):
        assert same(x, y), f"output {k} differs"


def test_the_autoreset_mode_is_checked_and_disabled_refuses_a_finished_env():
    with pytest.raises(ValueError, match="autoreset_mode"):
        VibratoryBedVectorEnv(num_envs=2, autoreset_mode="later")
    envs = VibratoryBedVectorEnv(num_envs=2, max_episode_steps=2, autoreset_mode="Disabled")
    assert envs.metadata["autoreset_mode"] == AutoresetMode.DISABLED
    assert VibratoryBedVectorEnv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    envs.reset(seed=0)
    actions = np.zeros((2, 5), np.float32)
    envs.step(actions)
    assert envs.step(actions)[3].all()
    with pytest.raises(ValueError, match="reset_mask"):
        envs.step(actions)
    for bad in (np.array([True]), np.array([1, 0]), np.zeros(2, bool), [True, False]):
        with pytest.raises(ValueError, match="reset_mask"):
            envs.reset(options={"reset_mask": bad})
    obs, info = envs.reset(options={"reset_mask": np.array([False, True])})
    assert info["_cycle"].tolist() == [False, True]
    with pytest.raises(ValueError, match=r"envs \[0\]"):
        envs.step(actions)


def test_native_equals_async_spawn():
    kwargs = {"max_episode_steps": 6}
    native = gym.make_vec(SEPARATION, num_envs=2, vectorization_mode="vector_entry_point",
                          **kwargs)  # fmt: skip
    spawned = gym.make_vec("seg_env:" + SEPARATION, num_envs=2, vectorization_mode="async",
                           vector_kwargs={"context": "spawn"}, **kwargs)  # fmt: skip
    for k, (x, y) in enumerate(zip(run(native, 14), run(spawned, 14), strict=True)):
        assert same(x[:4], y[:4]), f"step {k} differs"


def test_results_do_not_depend_on_the_thread_count():
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("needs two numba threads")
    results = []
    for threads in (1, 2):
        numba.set_num_threads(threads)
        results.append(run(gym.make_vec(MIXING, num_envs=4,
                                        vectorization_mode="vector_entry_point"), 12))  # fmt: skip
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert same(results[0], results[1])


def test_bad_actions_are_value_errors():
    envs = gym.make_vec(MIXING, num_envs=2, vectorization_mode="vector_entry_point")
    envs.reset(seed=0)
    for bad in (np.zeros((2, 4)), np.full((2, 5), np.nan), np.array([["a"] * 5] * 2)):
        with pytest.raises(ValueError, match="actions"):
            envs.step(bad)


def sb3_run(vec, steps, seed=3):
    vec.seed(seed)
    rng = np.random.default_rng(seed)
    out = [vec.reset()]
    for _ in range(steps):
        out.append(vec.step(rng.uniform(-1, 1, (vec.num_envs, 5)).astype(np.float32)))
    return out


def test_sb3_adapter_equals_dummy_vec_env():
    adapter = SB3VecEnv(VibratoryBedVectorEnv(num_envs=3, max_episode_steps=7,
                                              task="separation"))  # fmt: skip
    dummy = DummyVecEnv([lambda: gym.make(SEPARATION, max_episode_steps=7)] * 3)
    a, b = sb3_run(adapter, 20), sb3_run(dummy, 20)
    assert np.array_equal(a[0], b[0])
    ends = 0
    for x, y in zip(a[1:], b[1:], strict=True):
        assert np.array_equal(x[0], y[0]) and np.array_equal(x[1], y[1])
        assert x[1].dtype == y[1].dtype and np.array_equal(x[2], y[2])
        for ix, iy in zip(x[3], y[3], strict=True):
            assert ix.keys() == iy.keys()
            if "terminal_observation" in ix:
                ends += 1
                assert np.array_equal(ix["terminal_observation"], iy["terminal_observation"])
                assert ix["TimeLimit.truncated"] == iy["TimeLimit.truncated"]
    assert ends >= 3


def test_sb3_wrappers_work_on_the_adapter():
    vec = SB3VecEnv(VibratoryBedVectorEnv(num_envs=2, max_episode_steps=5))
    vec = VecNormalize(VecMonitor(VecCheckNan(vec, raise_exception=True)))
    vec.reset()
    for _ in range(12):
        obs, rewards, dones, infos = vec.step(np.zeros((2, 5), np.float32))
    assert obs.shape == (2, 23) and rewards.dtype == np.float32
    assert any("episode" in info for info in infos) or vec.venv.episode_count > 0
    assert vec.get_attr("task") == ["mixing", "mixing"]
    assert vec.env_is_wrapped(gym.Wrapper) == [False, False]


def test_short_ppo_run_on_the_adapter(tmp_path):
    code = f"""
import numpy as np
from stable_baselines3 import PPO
from seg_env.agents.sb3 import SB3VecEnv
from seg_env.envs.vector import VibratoryBedVectorEnv
vec = SB3VecEnv(VibratoryBedVectorEnv(num_envs=4, max_episode_steps=50))
model = PPO("MlpPolicy", vec, n_steps=64, batch_size=64, n_epochs=1, seed=0, verbose=0,
            device="cpu")
model.learn(total_timesteps=512)
model.save({str(tmp_path / "ppo")!r})
print("trained", model.num_timesteps)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=600)  # fmt: skip
    assert out.returncode == 0, out.stderr[-2000:]
    assert "trained 512" in out.stdout
    assert (tmp_path / "ppo.zip").exists()


def test_pickled_vector_env_keeps_its_envs_on_the_stacked_lattices():
    import pickle

    envs = VibratoryBedVectorEnv(num_envs=2, task="separation")
    envs.reset(seed=0)
    twin = pickle.loads(pickle.dumps(envs))
    envs.step(np.zeros((2, 5), np.float32))
    twin.step(np.zeros((2, 5), np.float32))
    assert twin.beds.cycle(0) == 1
    assert np.array_equal(twin.beds.state["owner"], envs.beds.state["owner"])
    a, b = twin.get_state(1), envs.get_state(1)
    assert same(a["engine"], b["engine"]) and a["potential"] == b["potential"]
    assert a["np_random"] == b["np_random"]
