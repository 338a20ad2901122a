"""agents/: schedules, the zoo config, the harness, and smoke runs of train / evaluate /
benchmark."""

import csv
import subprocess
import sys

import gymnasium as gym
import imageio.v3 as iio
import numpy as np
import pytest

from seg_env import ENV_IDS
from seg_env.agents import harness
from seg_env.agents.ppo import linear_schedule, load_hyperparams, sb3_kwargs
from seg_env.agents.schedules import SCHEDULES, make_schedule
from seg_env.envs.vector import VibratoryBedVectorEnv


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("action", ["continuous", "discrete"])
@pytest.mark.parametrize("name", list(SCHEDULES))
def test_every_schedule_gives_valid_actions(env_id, action, name):
    env = gym.make(env_id, action=action)
    schedule = make_schedule(name, env)
    obs, _ = env.reset(seed=0)
    state = None
    for _ in range(12):
        a, state = schedule.predict(obs, state=state)
        assert env.action_space.contains(a), (name, a)
        obs, *_ = env.step(a)
    assert state[0] == 12
    venv = VibratoryBedVectorEnv(num_envs=3, task=env.unwrapped.task, action=action)
    obs, _ = venv.reset(seed=0)
    actions, state = schedule.predict(obs, episode_start=np.ones(3, bool))
    assert actions.shape == (3, 5) and all(env.action_space.contains(x) for x in actions)
    assert state.tolist() == [1, 1, 1]


def test_schedules_follow_their_definitions():
    env = gym.make(ENV_IDS[0])
    obs, _ = env.reset(seed=0)
    ramp = make_schedule("ramp_up", env, start=1.0, end=5.0, cycles=4)
    lifts = [ramp.lifts(k, obs)[0] for k in range(6)]
    assert lifts == [1.0, 2.0, 3.0, 4.0, 5.0, 5.0]
    pulsed = make_schedule("pulsed", env, lift=4.0, rest=0.0, on_cycles=2, off_cycles=3)
    assert [pulsed.lifts(k, obs)[0] for k in range(6)] == [4, 4, 0, 0, 0, 4]
    inverse = make_schedule("inverse", env).lifts(0, obs)
    assert inverse[0] == inverse[-1] > inverse[2]
    centre = make_schedule("centre_peaked", env).lifts(0, obs)
    assert centre[2] > centre[0]
    with pytest.raises(ValueError, match="schedule"):
        make_schedule("sine", env)


def test_feedback_reacts_to_the_observed_segregation():
    env = gym.make(ENV_IDS[0])
    obs, _ = env.reset(seed=0)
    feedback = make_schedule("feedback", env)
    mixed = obs.copy()
    mixed[-2] = -0.2
    risen = obs.copy()
    risen[-2] = 0.4
    assert np.ptp(feedback.lifts(0, mixed)) == 0.0  # even lift while the intruders are low
    up = feedback.lifts(0, risen)
    assert up[0] > up[2]  # intruders up: lift the walls, not the centre


def test_zoo_config_resolves_defaults_floats_and_linear_schedules(tmp_path):
    hyper = load_hyperparams(ENV_IDS[0])
    assert hyper["n_timesteps"] == 2e5 and isinstance(hyper["n_timesteps"], float)
    assert hyper["gamma"] == 0.99 and hyper["n_envs"] == 16  # env block over the default
    kwargs = sb3_kwargs(hyper)
    assert kwargs["learning_rate"](1.0) == pytest.approx(3e-4)
    assert kwargs["learning_rate"](0.5) == pytest.approx(1.5e-4)
    assert kwargs["policy_kwargs"] == {"net_arch": [64, 64]}
    assert "n_envs" not in kwargs and "env_kwargs" not in kwargs
    assert linear_schedule(2.0)(0.25) == 0.5
    bad = tmp_path / "bad.yml"
    bad.write_text("default:\n  policy_kwargs: \"__import__('os')\"\n")
    with pytest.raises(ValueError, match="policy_kwargs"):
        sb3_kwargs(load_hyperparams(ENV_IDS[0], bad))


def test_ci95_and_censoring():
    mean, half = harness.ci95([1.0, 2.0, 3.0])
    assert mean == 2.0 and half == pytest.approx(4.303 * 1.0 / np.sqrt(3))
    eps = [harness.Episode("p", s, 0.0, 10, 0.1, t, 1.0) for s, t in enumerate([5, None, None])]
    row = harness.summarise(eps, 10)
    assert row["median T_all"] == "> 10" and row["censored"] == "2/3"
    eps[1].t_all = 7
    assert harness.summarise(eps, 10)["median T_all"] == "7"


def seg_env(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "seg_env.cli", *args], capture_output=True,
                          text=True, timeout=600, cwd=cwd)  # fmt: skip


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    out = tmp_path_factory.mktemp("train") / "run"
    result = seg_env("train", "--algo", "ppo", "--env", ENV_IDS[1], "--timesteps", "256",
                     "--seed", "1", "--out", str(out))  # fmt: skip
    return result, out


def test_train_smoke_run_saves_model_config_and_logs(trained):
    result, out = trained
    assert result.returncode == 0, result.stderr[-2000:]
    assert "trained" in result.stdout
    assert (out / "model.zip").exists() and (out / "config.yml").exists()
    assert "seed: 1" in (out / "config.yml").read_text()
    assert any((out / "tensorboard").rglob("events.out.tfevents*"))


def test_evaluate_smoke_run_of_a_model_and_a_schedule(trained, tmp_path):
    _, model = trained
    for policy in (str(model), "uniform"):
        result = seg_env("evaluate", policy, "--env", ENV_IDS[1], "--episodes", "2",
                         "--max-cycles", "15", "--out", str(tmp_path / "eval"))  # fmt: skip
        assert result.returncode == 0, result.stderr[-2000:]
        assert "| policy |" in result.stdout and (tmp_path / "eval" / "episodes.json").exists()


def test_benchmark_smoke_run_writes_csv_table_and_plots(trained, tmp_path):
    _, model = trained
    out = tmp_path / "bench"
    result = seg_env("benchmark", "--env", ENV_IDS[1], "--policies", "inverse", "pulsed",
                     str(model), "--seeds", "2", "--max-cycles", "15",
                     "--out", str(out))  # fmt: skip
    assert result.returncode == 0, result.stderr[-2000:]
    with open(out / "episodes.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert {r["policy"] for r in rows} == {"inverse", "pulsed", "ppo:run"}
    assert {int(r["seed"]) for r in rows} == {10000, 10001}
    table = (out / "summary.md").read_text()
    assert "± " in table and "median T_all" in table and "| IQM |" in table
    for png in (
        "s_vs_cycle.png",
        "returns.png",
        "returns_distribution.png",
        "return_vs_energy.png",
        "lift_profiles.png",
    ):
        assert iio.imread(out / png).ndim == 3


def test_bad_policy_is_a_one_line_error(tmp_path):
    result = seg_env("evaluate", "nonsense", "--env", ENV_IDS[0])
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert "uniform" in result.stderr


def test_the_random_schedule_draws_per_episode_whatever_the_batch():
    from seg_env.agents.harness import run_policy
    from seg_env.envs.vector import VibratoryBedVectorEnv

    probe = VibratoryBedVectorEnv(num_envs=1, task="mixing")
    seeds = [10_000, 10_001, 10_002]
    together = run_policy(make_schedule("random", probe), "random", {"task": "mixing"}, seeds, 8)
    alone = [run_policy(make_schedule("random", probe), "random", {"task": "mixing"}, [s], 8)[0]
             for s in seeds]  # fmt: skip
    assert [e.energy for e in together] == [e.energy for e in alone]
    assert len({e.energy for e in together}) == 3  # not one draw sequence for all
