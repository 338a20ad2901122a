"""seg_env: a cellular-automaton model of size segregation in a tapped granular bed."""

from seg_env.engine import CycleStats, Simulation
from seg_env.scenario import Scenario, available_scenarios, load_scenario

__version__ = "0.1.0"

ENV_IDS = ("seg_env/VibratoryMixing-v1", "seg_env/VibratorySeparation-v1")


def register_envs() -> None:
    """Register the two environments with Gymnasium (idempotent)."""
    from gymnasium.envs.registration import register, registry

    from seg_env.task import TASKS

    for env_id, task in zip(ENV_IDS, ("mixing", "separation"), strict=True):
        if env_id not in registry:
            register(
                id=env_id,
                entry_point="seg_env.env:VibratoryBedEnv",
                vector_entry_point="seg_env.vector:VibratoryBedVectorEnv",
                max_episode_steps=TASKS[task].horizon,
                kwargs={"task": task},
            )


register_envs()

__all__ = [
    "ENV_IDS",
    "CycleStats",
    "Scenario",
    "Simulation",
    "__version__",
    "available_scenarios",
    "load_scenario",
    "register_envs",
]
