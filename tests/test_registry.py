"""The table of registered ids: each version pins its rules, the env keyword arguments that
pin them are checked, and a shipped model is evaluated on the id it was trained on."""

from __future__ import annotations

import warnings

import gymnasium as gym
import pytest
import yaml

from seg_env import ENVS, VibratoryBedEnv
from seg_env.agents.ppo import shipped_models
from seg_env.cli import main
from seg_env.envs.registry import newest_ids, task_of
from seg_env.scenario import Dynamics


def make(env_id: str) -> gym.Env:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # v1 is out of date
        return gym.make(env_id)


def test_each_id_builds_what_its_entry_pins():
    newest = newest_ids()
    assert set(newest) == {"mixing", "separation"}
    for env_id, entry in ENVS.items():
        assert task_of(env_id) == entry.task and env_id.endswith(f"-v{entry.version}")
        lag = make(env_id).unwrapped.scenario.dynamics.intruder_lag
        pinned = entry.kwargs.get("dynamics", {}).get("intruder_lag", Dynamics.intruder_lag)
        assert lag == pinned, env_id
    for task, env_id in newest.items():
        assert ENVS[env_id].version == max(e.version for e in ENVS.values() if e.task == task)
    with pytest.raises(ValueError, match="CartPole"):
        task_of("CartPole-v1")


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [({"dynamics": {"intruder_lagg": 0.1}}, "intruder_lagg"),
     ({"dynamics": {"intruder_lag": 2.0}}, "intruder_lag"),
     ({"profile": {"shape": "zigzag"}}, "shape"),
     ({"dynamics": [0.1]}, "dynamics")],
)  # fmt: skip
def test_a_bad_override_names_its_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        VibratoryBedEnv(**kwargs)


def test_an_override_reaches_the_scenario_and_survives_a_switch():
    env = VibratoryBedEnv(task="separation", dynamics={"intruder_lag": 0.25},
                          profile={"amplitude": 2})  # fmt: skip
    assert env.scenario.dynamics.intruder_lag == 0.25
    assert env.scenario.container.profile.amplitude == 2
    env.reset(seed=0, options={"scenario": "fig15_large"})
    assert env.scenario.name == "fig15_large" and env.scenario.dynamics.intruder_lag == 0.25


def test_evaluate_refuses_an_id_other_than_the_models_own(capsys):
    name = "ppo-mixing-s0"
    recorded = yaml.safe_load((shipped_models()[name] / "config.yml").read_text())["env_id"]
    other = next(i for i in ENVS if i != recorded)
    assert main(["evaluate", name, "--env", other, "--seeds", "1", "--max-cycles", "2"]) == 2
    err = capsys.readouterr().err
    assert recorded in err and "config.yml" in err
