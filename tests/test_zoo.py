"""rl-baselines3-zoo reads the bundled PPO hyperparameters as shipped: configs/agents/ppo.yml
(rl_zoo3's format: one complete entry per registered id, built with YAML merge keys) and the
same table as the module seg_env.agents.zoo_hyperparams; `seg-env train` reads the same file."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import pytest
import yaml

from seg_env import ENV_IDS
from seg_env.agents import zoo_hyperparams
from seg_env.agents.ppo import CONFIG, load_hyperparams
from seg_env.envs.registry import newest_ids

ROOT = Path(__file__).resolve().parents[1]
ZOO_KEYS = ("policy", "n_timesteps")  # rl_zoo3 2.9.2 needs these in an entry (KeyError else)

#: What load_hyperparams gave for each registered id before ppo.yml took rl_zoo3's form (then a
#: `default:` block updated by each id's keys): the rewrite changes no resolved value or type.
BASE = {
    "policy": "MlpPolicy",
    "n_envs": 16,
    "n_timesteps": 200000.0,
    "n_steps": 128,
    "batch_size": 256,
    "n_epochs": 5,
    "gamma": 0.98,
    "gae_lambda": 0.95,
    "learning_rate": "lin_3e-4",
    "clip_range": 0.2,
    "ent_coef": 0.0,
    "policy_kwargs": "dict(net_arch=[64, 64])",
    "env_kwargs": {"obs": "features", "action": "continuous"},
}
BEFORE = {
    "seg_env/VibratoryMixing-v1": {**BASE, "gamma": 0.99},
    "seg_env/VibratorySeparation-v1": {**BASE, "gamma": 0.98},
}


def types(entry: dict) -> dict:
    return {key: type(value) for key, value in entry.items()}


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_every_registered_id_resolves_as_before(env_id):
    hyper = load_hyperparams(env_id)
    assert hyper == BEFORE[env_id]
    assert list(hyper) == list(BEFORE[env_id])  # the key order of a saved config.yml, too
    assert types(hyper) == types(BEFORE[env_id])  # n_timesteps a float, as !!float 2e5 reads


def test_the_file_has_one_complete_entry_per_registered_id_from_one_source():
    text = CONFIG.read_text()
    data = yaml.safe_load(text)
    assert "default" not in data  # an id missing from the file is an error, not a fallback
    assert set(data) == {"base", *ENV_IDS}
    for env_id in ENV_IDS:
        assert all(key in data[env_id] for key in ZOO_KEYS), env_id
    # every entry merges the shared block instead of copying it
    assert [line.strip() for line in text.splitlines()].count("<<: *base") == len(ENV_IDS)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_env_kwargs_are_the_registered_defaults(env_id):
    """rl_zoo3 passes an entry's env_kwargs to its training envs only (its evaluation env gets
    the command line's --env-kwargs): both must be the env `seg-env train` trains on."""
    env_kwargs = load_hyperparams(env_id)["env_kwargs"]
    plain, configured = gym.make(env_id), gym.make(env_id, **env_kwargs)
    assert plain.observation_space == configured.observation_space
    assert plain.action_space == configured.action_space
    assert plain.unwrapped.task == configured.unwrapped.task
    plain.close()
    configured.close()


def test_the_module_is_the_yaml_in_fresh_copies():
    assert zoo_hyperparams.hyperparams == {env_id: load_hyperparams(env_id) for env_id in ENV_IDS}
    first, second = (zoo_hyperparams.hyperparams[env_id] for env_id in ENV_IDS)
    assert first["env_kwargs"] is not second["env_kwargs"]  # rl_zoo3 edits the entry it picks
    built = zoo_hyperparams.build()
    built[ENV_IDS[0]]["env_kwargs"]["obs"] = "changed"
    assert zoo_hyperparams.build() == zoo_hyperparams.hyperparams


@pytest.mark.parametrize("env_id", ["seg_env/VibratoryMixing-v2", "CartPole-v1"])
def test_an_unregistered_id_is_a_value_error(env_id):
    with pytest.raises(ValueError, match="expected one of"):
        load_hyperparams(env_id)


def test_an_entry_relying_on_a_default_merge_is_a_value_error(tmp_path):
    old = tmp_path / "old.yml"  # the form of ppo.yml before: rl_zoo3 would drop the default
    old.write_text(f"default:\n  policy: MlpPolicy\n  n_timesteps: 100\n{ENV_IDS[0]}:\n"
                   "  gamma: 0.9\n")  # fmt: skip
    with pytest.raises(ValueError, match=r"lacks \['policy', 'n_timesteps'\]"):
        load_hyperparams(ENV_IDS[0], old)
    merged = tmp_path / "merged.yml"
    merged.write_text(f"default: &default\n  policy: MlpPolicy\n  n_timesteps: 100\n"
                      f"{ENV_IDS[0]}:\n  <<: *default\n  gamma: 0.9\n")  # fmt: skip
    assert load_hyperparams(ENV_IDS[0], merged) == {"policy": "MlpPolicy", "n_timesteps": 100,
                                                    "gamma": 0.9}  # fmt: skip
    assert load_hyperparams(ENV_IDS[1], merged) == {"policy": "MlpPolicy", "n_timesteps": 100}


def zoo_train(env_id: str, conf: str, log_folder: Path, cwd: Path) -> subprocess.CompletedProcess:
    """rl_zoo3's training command on the shipped hyperparameters, as short as it goes: -n 512
    still runs one rollout of n_envs 16 x n_steps 128 = 2048 steps and one PPO update."""
    command = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", env_id,
               "--gym-packages", "seg_env", "--conf-file", conf, "-n", "512", "--seed", "0",
               "-f", str(log_folder), "--eval-freq", "-1", "--num-threads", "1"]  # fmt: skip
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    return subprocess.run(command, capture_output=True, text=True, timeout=300, cwd=cwd, env=env)


@pytest.mark.parametrize("conf", ["configs/agents/ppo.yml", "seg_env.agents.zoo_hyperparams"])
@pytest.mark.parametrize("env_id", sorted(newest_ids().values()))
def test_rl_zoo3_trains_on_the_shipped_hyperparameters(env_id, conf, tmp_path):
    from stable_baselines3 import PPO

    # the YAML path from the repo root; the module from anywhere (no clone needed)
    cwd = ROOT if conf.endswith(".yml") else tmp_path
    result = zoo_train(env_id, conf, tmp_path / "logs", cwd)
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-3000:]
    assert "Warning" not in result.stderr, result.stderr[-3000:]
    assert "Overwriting n_timesteps with n=512" in result.stdout
    name = env_id.replace("/", "-")  # rl_zoo3's folder and file name of an id
    saved = tmp_path / "logs" / "ppo" / f"{name}_1" / f"{name}.zip"
    assert saved.is_file(), sorted(str(p) for p in (tmp_path / "logs").rglob("*"))
    model = PPO.load(saved, device="cpu")
    hyper = BEFORE[env_id]
    assert model.num_timesteps == hyper["n_envs"] * hyper["n_steps"]
    assert model.gamma == hyper["gamma"] and model.n_envs == hyper["n_envs"]
    assert (model.n_steps, model.batch_size, model.n_epochs) == (128, 256, 5)
    assert model.policy.net_arch == [64, 64]
    assert model.learning_rate(0.5) == pytest.approx(1.5e-4)  # lin_3e-4, halfway
    env = gym.make(env_id)
    assert model.observation_space == env.observation_space
    assert model.action_space == env.action_space
    env.close()
