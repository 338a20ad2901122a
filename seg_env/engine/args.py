"""The one adapter between the Python objects and the kernels' argument blocks.

Every kernel (:mod:`seg_env.engine.cycle`, :mod:`~seg_env.engine.pour`,
:mod:`~seg_env.engine.batch`) takes four tuples, built here and nowhere else:

- ``lat``: the lattice's state arrays, ``LATTICE_FIELDS`` (:mod:`seg_env.engine.state`);
- ``tab``: the shape tables (:meth:`ShapeTables.arrays`);
- ``prm``: the rule parameters of :class:`~seg_env.scenario.Dynamics`, ``PARAMETER_FIELDS``;
- ``scr``: the scratch arrays, ``SCRATCH_FIELDS``.

For a batch (the native vector env) the state and scratch arrays carry a leading lattice axis;
the order is the same.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from functools import lru_cache
from typing import Any

import numpy as np

from seg_env.codes import (
    FALL_LOWEST_FIRST,
    FALL_RIGID,
    FALL_SYNCHRONOUS,
    FALL_SYNCHRONOUS_DROP,
    FALL_UNZIP,
    SQRT3_HALF,
)
from seg_env.engine.templates import ShapeTables
from seg_env.scenario import Dynamics

LATTICE_FIELDS = ("owner", "counters", "centre", "kind", "vdir", "speed", "rng")
SCRATCH_FIELDS = ("stamp", "active", "move", "awake", "order", "flags")
PARAMETER_FIELDS = ("restitution", "friction", "max_speed", "fall", "quiet_substeps",
                    "max_substeps", "flow_window", "flow_drop", "intruder_lag")  # fmt: skip
# flow_window and flow_drop are derived from ``angle_of_repose`` (:func:`repose_window`)
REPOSE_WINDOWS = range(4, 17)  # columns a surface grain looks ahead to judge the slope


def fall_code(dyn: Dynamics) -> int:
    """The kernels' code for ``dynamics.fall``."""
    codes = {"rigid": FALL_RIGID, "synchronous": FALL_SYNCHRONOUS, "lowest_first":
             FALL_LOWEST_FIRST, "synchronous_drop": FALL_SYNCHRONOUS_DROP,
             "unzip": FALL_UNZIP}  # fmt: skip
    return codes[dyn.fall]


def repose_window(angle: float) -> tuple[int, int]:
    """The surface-flow rule's window ``W`` (columns) and drop ``d`` (rows) for an angle of
    repose of ``angle`` degrees: a surface particle flows when the surface ``k <= W`` columns
    beyond its edge lies more than ``(k * d) // W`` rows below its lowest cell, so the steepest
    stable slope is ``d`` rows per ``W`` columns, ``atan(d * sqrt(3)/2 / W)``. ``(W, d)`` is
    the best whole-row approximation of ``tan(angle)`` with ``W`` in 4..16 (the shortest ``W``
    among equals): a window rather than the nearest-neighbour rule, whose only angles on this
    lattice are 60 and about 41 degrees."""
    rows_per_column = math.tan(math.radians(angle)) / SQRT3_HALF

    def error(w: int) -> float:
        d = round(w * rows_per_column)
        return abs(math.degrees(math.atan(d * SQRT3_HALF / w)) - angle)

    window = min(REPOSE_WINDOWS, key=lambda w: (round(error(w), 9), w))
    return window, int(round(window * rows_per_column))


def repose_angle(window: int, drop: int) -> float:
    """The steepest stable slope of the rule, degrees (the angle ``(W, d)`` stands for)."""
    return math.degrees(math.atan(drop * SQRT3_HALF / window))


@lru_cache(maxsize=64)
def parameters(dyn: Dynamics) -> tuple:
    """``prm``: the rule parameters, typed as the kernels read them. Cached: ``Dynamics`` is
    frozen, and building the tuple (the repose window's search) took about 13 us of each
    cycle's 300 on ``fig14_medium`` (a development timing; docs/model.md, Speed)."""
    window, drop = repose_window(dyn.angle_of_repose)
    return (float(dyn.restitution), float(dyn.friction), int(dyn.max_speed), fall_code(dyn),
            int(dyn.quiet_substeps), int(dyn.max_substeps), window, drop,
            float(dyn.intruder_lag))  # fmt: skip


#: the dtype of each rule parameter as the kernels read it (``parameters``' order)
PARAMETER_DTYPES = (np.float64, np.float64, np.int64, np.int64, np.int64, np.int64, np.int64,
                    np.int64, np.float64)  # fmt: skip


def batch_parameters(dyns: Sequence[Dynamics]) -> tuple[np.ndarray, ...]:
    """``prm`` of a batch: one array per field of ``PARAMETER_FIELDS``, lattice ``i``'s value
    at ``[i]`` (:func:`parameters` of ``dyns[i]``), for :func:`seg_env.engine.batch.tap_batch`."""
    rows = [parameters(d) for d in dyns]
    return tuple(np.array([r[k] for r in rows], dtype)
                 for k, dtype in enumerate(PARAMETER_DTYPES))  # fmt: skip


def set_batch_parameters(prm: tuple[np.ndarray, ...], rows: Any, dyn: Dynamics) -> None:
    """Write ``dyn``'s parameters into the lattices ``rows`` of a batch's ``prm``."""
    for array, value in zip(prm, parameters(dyn), strict=True):
        array[rows] = value


def lattice_block(arrays: Mapping[str, np.ndarray] | object) -> tuple[np.ndarray, ...]:
    """``lat`` from a mapping of the state arrays or an object with them as attributes."""
    return _block(arrays, LATTICE_FIELDS)


def scratch_block(arrays: Mapping[str, np.ndarray] | object) -> tuple[np.ndarray, ...]:
    """``scr`` from a mapping of the scratch arrays or an object with them as attributes."""
    return _block(arrays, SCRATCH_FIELDS)


def kernel_args(state: object, scratch: object, tables: ShapeTables, dyn: Dynamics) -> tuple:
    """``(lat, tab, prm, scr)``, the blocks every kernel takes after its own arguments."""
    return lattice_block(state), tables.arrays(), parameters(dyn), scratch_block(scratch)


def _block(arrays: Mapping[str, np.ndarray] | object, fields: tuple[str, ...]) -> tuple:
    if isinstance(arrays, Mapping):
        return tuple(arrays[f] for f in fields)
    return tuple(getattr(arrays, f) for f in fields)
