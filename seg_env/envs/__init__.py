"""The env side: the Gymnasium env, the native vector env, the batch of beds they share and the
task (observation, reward, termination), with the table of registered ids."""

from seg_env.envs.env import VibratoryBedEnv
from seg_env.envs.registry import ENV_IDS, ENVS, register_envs, task_of
from seg_env.envs.vector import VibratoryBedVectorEnv

__all__ = [
    "ENVS",
    "ENV_IDS",
    "VibratoryBedEnv",
    "VibratoryBedVectorEnv",
    "register_envs",
    "task_of",
]
