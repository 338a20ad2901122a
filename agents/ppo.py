"""PPO baselines (stable-baselines3) on the native batched VectorEnv.

Hyperparameters come from ``configs/agents/ppo.yml`` in rl-baselines3-zoo's format; the
resolved configuration, the seed and the model are saved together in ``runs/<name>/``.
"""

from __future__ import annotations

import ast
import time
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Any

import yaml

from seg_env.agents.sb3 import SB3VecEnv
from seg_env.envs.registry import ENV_IDS, env_kwargs_of
from seg_env.envs.vector import VibratoryBedVectorEnv
from seg_env.resources import bundled, bundled_models

#: The zoo-style hyperparameters (package data: the repo's ``configs/agents/ppo.yml``).
CONFIG = bundled("agents", "ppo.yml")
ALGO_KEYS = ("policy", "n_envs", "n_timesteps", "env_kwargs", "policy_kwargs")


def linear_schedule(start: float):
    """A value falling linearly from ``start`` to 0 as SB3's progress goes from 1 to 0."""

    def value(progress_remaining: float) -> float:
        return progress_remaining * start

    return value


def load_hyperparams(env_id: str, path: str | Path | Traversable = CONFIG) -> dict[str, Any]:
    """``env_id``'s entry of a zoo-style file, as rl_zoo3 2.9.2 picks it: the env's own entry
    (complete: rl_zoo3 merges nothing into it; the bundled file builds its entries with YAML
    merge keys), else the file's ``default:`` entry, else a ``ValueError``. An id that is not
    registered is a ``ValueError`` naming the registered ones, and so is an entry that lacks
    keys of ``default:`` (the older form, merged here once, which rl_zoo3 reads differently)."""
    if env_id not in ENV_IDS:
        raise ValueError(f"{path}: got env {env_id!r}, expected one of {list(ENV_IDS)}")
    source = Path(path) if isinstance(path, str) else path
    data = yaml.safe_load(source.read_text()) or {}
    if env_id not in data and "default" not in data:
        raise ValueError(f"{path}: got no entry for {env_id!r} and no 'default' entry")
    entry = data[env_id] if env_id in data else data["default"]
    missing = [key for key in data.get("default", {}) if key not in entry]
    if missing:  # the older form of this file, which rl_zoo3 (and so this) would not merge
        raise ValueError(f"{path}: the entry of {env_id!r} lacks {missing} of 'default', which "
                         "rl_zoo3 does not merge in: write the entry as `<<: *default` (an "
                         "anchor `default: &default`) and its changes")  # fmt: skip
    return dict(entry)


def sb3_kwargs(hyper: dict[str, Any]) -> dict[str, Any]:
    """PPO keyword arguments from a resolved block (``lin_`` schedules, policy_kwargs)."""
    out = {}
    for key, value in hyper.items():
        if key in ALGO_KEYS:
            continue
        if isinstance(value, str) and value.startswith("lin_"):
            value = linear_schedule(float(value[4:]))
        out[key] = value
    if "policy_kwargs" in hyper:
        text = hyper["policy_kwargs"]
        out["policy_kwargs"] = _policy_kwargs(text) if isinstance(text, str) else dict(text)
    return out


def _policy_kwargs(text: str) -> dict:
    """``"dict(net_arch=[64, 64])"`` -> a dict, parsed as literals only (no code is run)."""
    node = ast.parse(text, mode="eval").body
    if not (isinstance(node, ast.Call) and getattr(node.func, "id", None) == "dict"):
        raise ValueError(f"policy_kwargs: got {text!r}, expected dict(key=literal, ...)")
    return {kw.arg: ast.literal_eval(kw.value) for kw in node.keywords}


def make_vec(env_id: str, n_envs: int, env_kwargs: dict, max_episode_steps: int = 200):
    """``n_envs`` native envs of ``env_id`` (its task and pins) behind SB3's interface."""
    return SB3VecEnv(VibratoryBedVectorEnv(num_envs=n_envs, max_episode_steps=max_episode_steps,
                                           **env_kwargs_of(env_id), **env_kwargs))  # fmt: skip


def train(env_id: str, out: Path, timesteps: int | None = None, seed: int = 0,
          config: str | Path = CONFIG, progress: bool = True, eval_freq: int | None = None,
          overrides: dict[str, Any] | None = None,
          env_seed: int | None = None) -> dict[str, Any]:  # fmt: skip
    """Train PPO; saves ``model.zip``, ``config.yml`` (resolved, with the seed) and logs.
    ``overrides`` replace keys of the config's block (``env_kwargs`` is merged). ``env_seed``:
    the training envs' first seeds are ``env_seed + i`` (unset: SB3's ``seed + i``)."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback
    from stable_baselines3.common.vec_env import VecMonitor

    hyper = load_hyperparams(env_id, config)
    for key, value in (overrides or {}).items():
        if key == "env_kwargs":
            value = {**hyper.get("env_kwargs", {}), **value}
        hyper[key] = value
    n_envs = int(hyper.get("n_envs", 8))
    total = int(timesteps if timesteps is not None else hyper.get("n_timesteps", 1e5))
    env_kwargs = dict(hyper.get("env_kwargs", {}))
    out.mkdir(parents=True, exist_ok=True)
    venv = VecMonitor(make_vec(env_id, n_envs, env_kwargs))
    eval_env = VecMonitor(make_vec(env_id, 2, env_kwargs))
    kwargs = sb3_kwargs(hyper)
    model = PPO(hyper.get("policy", "MlpPolicy"), venv, seed=seed, device="cpu", verbose=0,
                tensorboard_log=str(out / "tensorboard"), **kwargs)  # fmt: skip
    if env_seed is not None:
        venv.seed(env_seed)  # after PPO's own seeding, which seeds the envs from ``seed``
    every = eval_freq or max(total // (5 * n_envs), 1)
    callbacks = [
        EvalCallback(eval_env, n_eval_episodes=2, eval_freq=every, best_model_save_path=str(out),
                     log_path=str(out / "eval"), deterministic=True, verbose=0),
        CheckpointCallback(save_freq=every, save_path=str(out / "checkpoints"),
                           name_prefix="ppo"),
    ]  # fmt: skip
    start = time.perf_counter()
    model.learn(total_timesteps=total, callback=callbacks, progress_bar=progress)
    seconds = time.perf_counter() - start
    model.save(out / "model.zip")
    resolved = {"env_id": env_id, "algo": "ppo", "seed": seed, "n_timesteps": total,
                **({"env_seed": env_seed} if env_seed is not None else {}),
                **{k: v for k, v in hyper.items() if k != "n_timesteps"}}  # fmt: skip
    (out / "config.yml").write_text(yaml.safe_dump(resolved, sort_keys=False))
    return {"timesteps": model.num_timesteps, "seconds": seconds, "out": str(out)}


#: The shipped baselines: one folder per model (``model.zip``, ``config.yml``, ``record.yml``),
#: written by ``make baselines``; ``seg-env evaluate NAME`` runs them with no training.
MODELS = Path(str(bundled_models()))  # a real folder: the wheel is installed unzipped


def shipped_models() -> dict[str, Path]:
    """``{name: folder}`` of the shipped PPO models."""
    if not MODELS.is_dir():
        return {}
    return {p.name: p for p in sorted(MODELS.iterdir()) if (p / "model.zip").is_file()}


def load_model(path: str | Path):
    """A saved PPO model (``model.zip`` or a run folder holding one)."""
    from stable_baselines3 import PPO

    path = Path(path)
    if path.is_dir():
        path = path / "model.zip"
    return PPO.load(path, device="cpu")
