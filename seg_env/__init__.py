"""seg_env: a cellular-automaton model of size segregation in a tapped granular bed."""

from seg_env.engine import CycleStats, Simulation
from seg_env.scenario import Scenario, available_scenarios, load_scenario

__version__ = "0.1.0"

__all__ = [
    "CycleStats",
    "Scenario",
    "Simulation",
    "__version__",
    "available_scenarios",
    "load_scenario",
]
