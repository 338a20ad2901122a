"""A discrete-element (DEM) reference for the CA: the same scenarios as pymunk discs.

Needs the optional extra ``seg_env[dem]`` (pymunk). See docs/dem.md for the model, its scale
(d = 1 mm, g = 9.81 m/s^2), every parameter, the tap cycle, the rest criterion and the
rasterisation of a bed onto the scenario's lattice.
"""

from seg_env.lab.dem.params import (
    D_LATTICE,
    G_MM,
    ROW_MM,
    DemCycle,
    DemParams,
    DemPositions,
    intruder_diameter,
    lift_mm,
)
from seg_env.lab.dem.raster import lattice_to_mm, mm_to_lattice, rasterise
from seg_env.lab.dem.sim import DemSimulation

__all__ = [
    "D_LATTICE",
    "G_MM",
    "ROW_MM",
    "DemCycle",
    "DemParams",
    "DemPositions",
    "DemSimulation",
    "intruder_diameter",
    "lattice_to_mm",
    "lift_mm",
    "mm_to_lattice",
    "rasterise",
]
