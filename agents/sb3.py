"""Stable-Baselines3's ``VecEnv`` interface over the native vector env (imports SB3)."""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv as VecEnvBase

from seg_env.envs.task import info_list
from seg_env.envs.vector import VibratoryBedVectorEnv


class SB3VecEnv(VecEnvBase):
    """Stable-Baselines3 ``VecEnv`` over :class:`~seg_env.envs.vector.VibratoryBedVectorEnv`.

    SB3 resets an env in the step that ends its episode: the returned observation is the new
    episode's first, the last one is ``infos[i]["terminal_observation"]``, and
    ``infos[i]["TimeLimit.truncated"]`` (on every step) tells a time limit from a real end, as
    SB3's ``DummyVecEnv`` does. Rewards are float32, ``dones = terminated | truncated``.
    ``get_attr``/``set_attr`` read and write the vector env's attributes, which its envs share
    (``observation_space`` and ``action_space`` are one env's; ``set_attr`` sets it for all);
    ``env_method`` calls a vector env method that takes the env's index as its first argument
    (``get_state``, ``set_state``, ``reset_one``).
    """

    def __init__(self, venv: VibratoryBedVectorEnv) -> None:
        self.venv = venv
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        obs = np.zeros(self.venv.observation_space.shape, self.venv.observation_space.dtype)
        for i in range(self.num_envs):
            obs[i], self.reset_infos[i] = self.venv.reset_one(
                i, seed=self._seeds[i], options=self._options[i] or None
            )
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> tuple:
        obs, rewards, terminated, truncated, info = self.venv.advance(self._actions)
        dones = terminated | truncated
        infos = info_list(info, self.num_envs)
        for i in range(self.num_envs):
            infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            if dones[i]:
                infos[i]["terminal_observation"] = obs[i].copy()
                obs[i], self.reset_infos[i] = self.venv.reset_one(i)
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        single = {"observation_space": "single_observation_space",
                  "action_space": "single_action_space"}  # fmt: skip
        value = getattr(self.venv, single.get(attr_name, attr_name))
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name: str, *args: Any, indices: Any = None,
                   **kwargs: Any) -> list[Any]:  # fmt: skip
        method = getattr(self.venv, method_name)
        return [method(i, *args, **kwargs) for i in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> list[np.ndarray | None]:
        frames = self.venv.render()
        return list(frames) if frames is not None else [None] * self.num_envs
