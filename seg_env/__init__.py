"""seg_env: a cellular-automaton model of size segregation in a tapped granular bed, and
Gymnasium envs for its control."""

from seg_env.engine import CycleStats, Simulation
from seg_env.envs.env import VibratoryBedEnv
from seg_env.envs.registry import ENV_IDS, ENVS, register_envs
from seg_env.envs.vector import VibratoryBedVectorEnv
from seg_env.scenario import Scenario, available_scenarios, load_scenario

__version__ = "0.4.0"

register_envs()

__all__ = [
    "ENVS",
    "ENV_IDS",
    "CycleStats",
    "Scenario",
    "Simulation",
    "VibratoryBedEnv",
    "VibratoryBedVectorEnv",
    "__version__",
    "available_scenarios",
    "load_scenario",
    "register_envs",
]
