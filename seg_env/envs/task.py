"""The two tasks, written once: their parameters, and the action pipeline, observation, reward
terms, info and episode end as functions of batched bed measures (leading lattice axis).

The single env (:mod:`seg_env.envs.env`) is a batch of one and the native vector env
(:mod:`seg_env.envs.vector`) a batch of N; both call these functions through
:class:`seg_env.envs.beds.BedBatch`, so a lattice gives the same numbers in either.

Rewards (per cycle; ``E`` is the cycle's mass-weighted mean lift over ``max_lift``, in [0, 1]):

- **mixing** ("keep the bed mixed while it vibrates"): ``segregation = -segregation_weight *
  |S|`` and ``energy = -energy_cost * E``. S = (<z>_intruders - <z>_small) / bed height is used
  rather than Lacey's index because S is what the Brazil nut effect changes (intruders rise),
  it is signed (an inverted bed is not "mixed"), defined for any number of intruders and needs
  no bin size; Lacey's index over square bins is noisy with 16 intruders and bins two
  diameters wide, and bounded by the particles per bin. Lacey's index stays in ``info``.
- **separation** ("every intruder at the surface, soon, with little lift"): the episode ends at
  T_all (every intruder holds some column's top cell); each cycle until then costs ``time =
  -time_cost`` and ``energy = -energy_cost * E``; ``progress = progress_weight * (Phi' - Phi)``
  is a potential-based shaping term (Ng, Harada & Russell 1999) with the potential

      Phi = -mean over intruders of u,  u = 0 at the surface, else (1 + d) / 2,

  where d is the intruder's depth (rows of bed above its centre in its centre column over the
  bed height, clipped to [0, 1]). Phi is 0 exactly when every intruder is up, so an episode
  that reaches T_all returns ``-(time_cost * T_all + energy_cost * sum E) - progress_weight *
  Phi_0``: from one start bed, the sooner and cheaper the better, and the shaping only adds
  the start's constant. A truncated episode keeps ``progress_weight * Phi_end <=
  -progress_weight / (2 n_intruders)``: it scores below one that finished with about the
  same energy.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np
from gymnasium import spaces
from numba import njit

from seg_env.codes import SMALL, SPECIES_VOID, WALL
from seg_env.engine.batch import measure_batch
from seg_env.scenario import Scenario

TASK_NAMES = ("mixing", "separation")
OBS_MODES = ("features", "image", "surface")
ACTION_MODES = ("continuous", "discrete")
INFO_KEYS = (
    "cycle",
    "segregation_index",
    "lacey_index",
    "intruders_at_surface",
    "n_intruders",
    "mean_lift",
    "action_clipped",
    "rewards",
)
# summary columns written by :func:`evaluate`
S_INDEX, MEAN_Z, N_UP, POTENTIAL = range(4)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)


@dataclass(frozen=True)
class TaskParams:
    """What a task is: its default scenario, horizon, action and observation layout, and the
    weights of its reward terms (see the module docstring)."""

    name: str
    scenario: str
    horizon: int = 200  # cycles: the registered time limit, and the scale of the cycle feature
    n_zones: int = 5  # action zones across the width
    n_bands: int = 3  # depth bands per zone in the features
    max_lift: int = 5  # rows
    min_mean_lift: float = 0.0  # rows; a lower mean is raised to it (the process keeps running)
    energy_cost: float = 0.0  # per unit of E
    time_cost: float = 0.0  # per cycle (separation)
    segregation_weight: float = 0.0  # per unit of |S| (mixing)
    progress_weight: float = 0.0  # of the potential's change (separation)
    ends_at_t_all: bool = False  # terminate when every intruder is at the surface

    def __post_init__(self) -> None:
        if self.name not in TASK_NAMES:
            raise ValueError(f"task: got {self.name!r}, expected one of {TASK_NAMES}")
        if not isinstance(self.scenario, str) or not self.scenario:
            raise ValueError(f"scenario: got {self.scenario!r}, expected a scenario name")
        for name, top in (("horizon", 10**9), ("n_zones", 10**4), ("n_bands", 64),
                          ("max_lift", 10**4)):  # fmt: skip
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise ValueError(f"{name}: got {value!r}, expected an integer in [1, {top}]")
            if not 1 <= value <= top:
                raise ValueError(f"{name}: got {value!r}, expected an integer in [1, {top}]")
        for name in ("min_mean_lift", "energy_cost", "time_cost", "segregation_weight",
                     "progress_weight"):  # fmt: skip
            value = getattr(self, name)
            if not _is_number(value) or not np.isfinite(value) or value < 0:
                raise ValueError(f"{name}: got {value!r}, expected a finite number >= 0")
        if self.min_mean_lift > self.max_lift:
            raise ValueError(
                f"min_mean_lift: got {self.min_mean_lift!r}, expected rows in "
                f"[0, {self.max_lift}] (max_lift)"
            )
        if not isinstance(self.ends_at_t_all, bool):
            raise ValueError(f"ends_at_t_all: got {self.ends_at_t_all!r}, expected a bool")


TASKS = {
    "mixing": TaskParams("mixing", "mixing_medium", min_mean_lift=1.0, energy_cost=0.1,
                         segregation_weight=1.0),
    "separation": TaskParams("separation", "fig14_medium", energy_cost=0.05, time_cost=1.0,
                             progress_weight=20.0, ends_at_t_all=True),
}  # fmt: skip
TUNABLE = tuple(f.name for f in fields(TaskParams) if f.name not in ("name", "scenario"))


def task_params(task: str, **overrides: Any) -> TaskParams:
    """The task's defaults with ``overrides`` (fields of :class:`TaskParams`; ``None`` keeps
    the default)."""
    if task not in TASKS:
        raise ValueError(f"task: got {task!r}, expected one of {TASK_NAMES}")
    unknown = set(overrides) - set(TUNABLE)
    if unknown:
        raise ValueError(f"task parameters: got {sorted(unknown)}, expected some of {TUNABLE}")
    return replace(TASKS[task], **{k: v for k, v in overrides.items() if v is not None})


@dataclass(frozen=True)
class TaskLayout:
    """The fixed arrays of one task on one scenario (columns, zones, particles)."""

    width: int
    rows: int  # height + headroom: the normaliser of heights
    species: np.ndarray  # (P,) int32 species id per particle
    small: np.ndarray  # (P,) bool
    intruders: np.ndarray  # (I,) int64 ids of the non-small particles
    n_species: int
    zone_of_column: np.ndarray  # (W,) int64
    zone_columns: np.ndarray  # (n_zones,) int64 columns per zone
    zone_centres: np.ndarray  # (n_zones,) float64 column of each zone's centre
    attenuation: np.ndarray  # (W,) float64 the container's wall-friction factor


def task_layout(params: TaskParams, scenario: Scenario, species: np.ndarray) -> TaskLayout:
    """The layout of ``params`` on ``scenario`` (whose particles have ``species``)."""
    box = scenario.container
    if params.n_zones > box.width:
        raise ValueError(
            f"n_zones: got {params.n_zones}, expected an integer in [1, {box.width}] (the width)"
        )
    if params.max_lift > box.headroom:
        raise ValueError(
            f"max_lift: got {params.max_lift}, expected an integer in [1, {box.headroom}] "
            "(the headroom)"
        )
    zone_of = np.minimum((np.arange(box.width) * params.n_zones) // box.width,
                         params.n_zones - 1).astype(np.int64)  # fmt: skip
    species = np.ascontiguousarray(species, np.int32)
    return TaskLayout(
        width=box.width,
        rows=box.height + box.headroom,
        species=species,
        small=species == SMALL,
        intruders=np.flatnonzero(species != SMALL).astype(np.int64),
        n_species=int(species.max()),
        zone_of_column=zone_of,
        zone_columns=np.bincount(zone_of, minlength=params.n_zones).astype(np.int64),
        zone_centres=(np.arange(params.n_zones) + 0.5) * box.width / params.n_zones - 0.5,
        attenuation=np.ascontiguousarray(box.profile.attenuation(box.width), np.float64),
    )


# ---------------------------------------------------------------------- spaces


def action_space(params: TaskParams, mode: str) -> spaces.Space:
    """``continuous``: Box(-1, 1, (n_zones,)); ``discrete``: MultiDiscrete of max_lift + 1."""
    if mode == "continuous":
        return spaces.Box(-1.0, 1.0, (params.n_zones,), np.float32)
    return spaces.MultiDiscrete([params.max_lift + 1] * params.n_zones)


def observation_space(params: TaskParams, layout: TaskLayout, mode: str,
                      grid_shape: tuple[int, int]) -> spaces.Box:  # fmt: skip
    """The observation space of ``mode`` (see the env's docstring)."""
    if mode == "features":
        n = n_features(params)
        low = np.zeros(n, np.float32)
        low[-2] = -1.0
        return spaces.Box(low, np.ones(n, np.float32), (n,), np.float32)
    if mode == "image":
        return spaces.Box(0, 255, (3, *grid_shape), np.uint8)
    width = layout.width
    high = np.ones(2 * width, np.float32)
    high[width:] = layout.n_species
    return spaces.Box(np.zeros(2 * width, np.float32), high, (2 * width,), np.float32)


def n_features(params: TaskParams) -> int:
    """Length of the ``features`` observation."""
    return params.n_zones * (1 + params.n_bands) + 3


# ---------------------------------------------------------------------- the action


def check_actions(actions: Any, n: int, n_zones: int, name: str = "actions") -> np.ndarray:
    """``actions`` as finite float64 ``(n, n_zones)``; a ValueError that names the problem."""
    arr = np.asarray(actions)
    if arr.shape != (n, n_zones):
        expected = (n_zones,) if name == "action" else (n, n_zones)
        got = arr.shape[1:] if name == "action" and arr.ndim else arr.shape
        raise ValueError(f"{name}: got shape {got}, expected {expected}")
    if arr.dtype.kind not in "iuf":
        raise ValueError(f"{name}: got dtype {arr.dtype}, expected numbers")
    arr = arr.astype(np.float64)
    if not np.isfinite(arr).all():
        raise ValueError(f"{name}: got {arr.tolist()}, expected finite values")
    return arr


@njit(cache=True)
def lifts_from_actions(actions, discrete, max_lift, zone_centres, attenuation, min_mean_lift,
                       column_cells, lifts, clipped, mean_lift):  # fmt: skip
    """The action pipeline, per lattice ``i``: each zone's value commands ``(a + 1) / 2 *
    max_lift`` rows (continuous, ``a`` clipped to [-1, 1]) or ``floor(a)`` rows (discrete,
    clipped to [0, max_lift]) at the zone's centre column; linear between zone centres and flat
    beyond; times the wall-friction ``attenuation``; raised uniformly to a mean of
    ``min_mean_lift``; clipped to [0, max_lift]; rounded half up to whole rows into ``lifts[i]``
    (``attenuation[i]``: lattice ``i``'s, ``(n, W)``).
    ``clipped[i]``: some value was outside the space; ``mean_lift[i]``: the lift's mean over
    the bed's particle cells ``column_cells[i]`` (the bed before the lift), rows."""
    n, n_zones = actions.shape
    width = attenuation.shape[1]
    commanded = np.empty(n_zones)
    profile = np.empty(width)
    for i in range(n):
        was = False
        for k in range(n_zones):
            a = actions[i, k]
            if discrete:
                v = min(max(np.floor(a), 0.0), float(max_lift))
                commanded[k] = v
            else:
                v = min(max(a, -1.0), 1.0)
                commanded[k] = (v + 1.0) / 2.0 * max_lift
            if v != a:
                was = True
        clipped[i] = was
        total = 0.0
        for c in range(width):
            x = float(c)
            if n_zones == 1 or x <= zone_centres[0]:
                v = commanded[0]
            elif x >= zone_centres[n_zones - 1]:
                v = commanded[n_zones - 1]
            else:  # as np.interp: zone_centres[k] <= x < zone_centres[k + 1]
                k = 0
                while zone_centres[k + 1] <= x:
                    k += 1
                slope = (commanded[k + 1] - commanded[k]) / (zone_centres[k + 1] - zone_centres[k])
                v = slope * (x - zone_centres[k]) + commanded[k]
            profile[c] = v * attenuation[i, c]
            total += profile[c]
        raise_by = min_mean_lift - total / width
        lifted = 0.0
        cells = 0.0
        for c in range(width):
            v = profile[c] + raise_by if raise_by > 0.0 else profile[c]
            v = min(max(v, 0.0), float(max_lift))
            lifts[i, c] = np.int64(np.floor(v + 0.5))
            lifted += column_cells[i, c] * lifts[i, c]
            cells += column_cells[i, c]
        mean_lift[i] = lifted / max(cells, 1.0)


# ---------------------------------------------------------------------- measures -> task


@njit(cache=True)
def measure_and_evaluate(mask, owner, centre, species, zone_of_column, n_zones, n_bands,
                         bin_size, surface, top_owner, band_total, band_intruder, bin_total,
                         bin_intruder, bin_particles, column_cells, n_bins, lacey, small,
                         intruders, zone_columns, rows, counters, horizon, summary, at_top,
                         features):  # fmt: skip
    """:func:`seg_env.engine.batch.measure_batch` then :func:`evaluate`, in one call from
    Python (a single env's step pays one dispatch, not two)."""
    measure_batch(mask, owner, centre, species, zone_of_column, n_zones, n_bands, bin_size,
                  surface, top_owner, band_total, band_intruder, bin_total, bin_intruder,
                  bin_particles, column_cells, n_bins, lacey)  # fmt: skip
    evaluate(mask, centre, small, intruders, surface, top_owner, band_intruder, band_total,
             zone_of_column, zone_columns, rows, counters, horizon, summary, at_top,
             features)  # fmt: skip


@njit(cache=True)
def evaluate(mask, centre, small, intruders, surface, top_owner, band_intruder, band_total,
             zone_of_column, zone_columns, rows, counters, horizon, summary, at_top,
             features):  # fmt: skip
    """Per lattice ``i`` with ``mask[i]``: ``summary[i]`` = (S, mean intruder centre height /
    rows, intruders at the surface, the separation potential Phi), ``at_top[i]`` per intruder,
    and, when ``features`` has columns, the ``features`` observation (clipped to its space);
    ``counters[i, 0]`` is lattice ``i``'s cycle."""
    n, n_particles = centre.shape[0], centre.shape[1]
    width = surface.shape[1]
    n_zones = zone_columns.shape[0]
    n_intr = intruders.shape[0]
    n_small = 0
    for p in range(n_particles):
        if small[p]:
            n_small += 1
    for i in range(n):
        if not mask[i]:
            continue
        bed = 0.0
        for c in range(width):
            bed += surface[i, c]
        bed = max(bed / width, 1.0)
        z_small = 0.0
        z_big = 0.0
        for p in range(n_particles):
            z = centre[i, p, 0] - 1.0
            if small[p]:
                z_small += z
            else:
                z_big += z
        if n_small == 0 or n_intr == 0:
            s = np.nan
        else:
            s = (z_big / n_intr - z_small / n_small) / bed
        up = 0
        u_sum = 0.0
        for j in range(n_intr):
            p = intruders[j]
            shown = False
            for c in range(width):
                if top_owner[i, c] == p:
                    shown = True
                    break
            at_top[i, j] = shown
            if shown:
                up += 1
            else:
                col = centre[i, p, 1] - 1
                depth = (surface[i, col] - 1.0 - (centre[i, p, 0] - 1.0)) / bed
                u_sum += 0.5 * (1.0 + min(max(depth, 0.0), 1.0))
        summary[i, 0] = s
        summary[i, 1] = z_big / n_intr / rows if n_intr > 0 else 0.0
        summary[i, 2] = up
        summary[i, 3] = -u_sum / n_intr if n_intr > 0 else 0.0
        if features.shape[1] == 0:
            continue
        acc = np.zeros(n_zones)
        for c in range(width):
            acc[zone_of_column[c]] += surface[i, c]
        for k in range(n_zones):
            features[i, k] = min(max(acc[k] / zone_columns[k] / rows, 0.0), 1.0)
        nb = band_total.shape[1]
        for b in range(nb):
            features[i, n_zones + b] = min(band_intruder[i, b] / max(band_total[i, b], 1), 1.0)
        f = n_zones + nb
        features[i, f] = min(max(summary[i, 1], 0.0), 1.0)
        features[i, f + 1] = 0.0 if np.isnan(s) else min(max(s, -1.0), 1.0)
        features[i, f + 2] = min(counters[i, 0] / horizon, 1.0)


def observe(mode: str, layout: TaskLayout, owner: np.ndarray, surface: np.ndarray,
            top_owner: np.ndarray, features: np.ndarray) -> np.ndarray:  # fmt: skip
    """The observations ``(N, ...)`` of ``mode``: ``features`` as :func:`evaluate` wrote them,
    ``image`` from the grids ``owner`` ``(N, H, W)``, ``surface`` from the measures."""
    if mode == "features":
        return features.copy()
    species = layout.species
    if mode == "image":
        grid = owner[:, ::-1]  # floor at the bottom row
        sp = np.where(grid >= 0, species[np.maximum(grid, 0)], SPECIES_VOID)
        image = np.stack([sp == SMALL, sp > SMALL, grid == WALL], axis=1)
        return np.ascontiguousarray(image.astype(np.uint8) * 255)
    top = np.where(top_owner >= 0, species[np.maximum(top_owner, 0)], SPECIES_VOID)
    return np.concatenate([surface / layout.rows, top], axis=1).astype(np.float32)


#: the reward terms of each task, in the order they are summed
TERM_KEYS = {"mixing": ("segregation", "energy"), "separation": ("time", "energy", "progress")}


@njit(cache=True)
def rewards_into(mask, mixing, segregation_weight, energy_cost, max_lift, time_cost,
                 progress_weight, summary, mean_lift, potential, terms):  # fmt: skip
    """The reward terms (``TERM_KEYS``' order, ``terms`` ``(k, N)``) of each lattice ``i`` with
    ``mask[i]`` for the cycle just run; ``potential[i]`` (the separation potential at the last
    observation) becomes the new one. The others' terms are left as they were."""
    for i in range(summary.shape[0]):
        if not mask[i]:
            continue
        energy = -energy_cost * mean_lift[i] / max_lift
        if mixing:
            s = summary[i, S_INDEX]
            terms[0, i] = -segregation_weight * abs(0.0 if np.isnan(s) else s)
            terms[1, i] = energy
        else:
            terms[0, i] = -time_cost
            terms[1, i] = energy
            terms[2, i] = progress_weight * (summary[i, POTENTIAL] - potential[i])
        potential[i] = summary[i, POTENTIAL]


def reward_terms(
    params: TaskParams,
    summary: np.ndarray,
    potential: np.ndarray,
    mean_lift: np.ndarray,
    mask: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """The reward terms of each lattice (in ``mask``, default all) for the cycle just run
    (arrays ``(N,)``, keyed by ``TERM_KEYS``); ``potential`` (the potential at the last
    observation) is updated in place to the new one."""
    n = summary.shape[0]
    mask = np.ones(n, bool) if mask is None else mask
    keys = TERM_KEYS[params.name]
    terms = np.zeros((len(keys), n))
    rewards_into(mask, params.name == "mixing", float(params.segregation_weight),
                 float(params.energy_cost), float(params.max_lift), float(params.time_cost),
                 float(params.progress_weight), summary, mean_lift, potential,
                 terms)  # fmt: skip
    return dict(zip(keys, terms, strict=True))


def zero_terms(params: TaskParams, n: int) -> dict[str, np.ndarray]:
    """The reward terms of a reset (all zero), with the task's keys."""
    return {k: np.zeros(n) for k in TERM_KEYS[params.name]}


def total_reward(terms: dict[str, np.ndarray]) -> np.ndarray:
    """The reward: the terms summed in their order."""
    values = iter(terms.values())
    total = next(values).copy()
    for v in values:
        total = total + v
    return total


def describe_reward(params: TaskParams) -> str:
    """The task's reward per cycle in one line (for reports)."""
    if params.name == "mixing":
        return (f"-{params.segregation_weight:g} |S| - {params.energy_cost:g} E per cycle; "
                f"truncated at {TASKS[params.name].horizon} cycles (the registered time "
                "limit)")  # fmt: skip
    return (f"-{params.time_cost:g} - {params.energy_cost:g} E + {params.progress_weight:g} "
            "(Phi' - Phi) per cycle until every intruder is at the surface (T_all); "
            f"truncated at {TASKS[params.name].horizon} cycles (the registered time "
            "limit)")  # fmt: skip


def terminated(params: TaskParams, summary: np.ndarray, n_intruders: int) -> np.ndarray:
    """Separation ends when every intruder is at the surface; mixing never terminates."""
    if not params.ends_at_t_all:
        return np.zeros(summary.shape[0], bool)
    return summary[:, N_UP] >= n_intruders


def info_arrays(cycle: np.ndarray, summary: np.ndarray, lacey: np.ndarray, n_intruders: int,
                mean_lift: np.ndarray, clipped: np.ndarray,
                terms: dict[str, np.ndarray]) -> dict[str, Any]:  # fmt: skip
    """``info`` of every lattice, one array per key (``INFO_KEYS``; ``rewards`` a dict)."""
    n = cycle.shape[0]
    return {
        "cycle": cycle.astype(np.int64),
        "segregation_index": summary[:, S_INDEX].copy(),
        "lacey_index": lacey.astype(np.float64),
        "intruders_at_surface": summary[:, N_UP].astype(np.int64),
        "n_intruders": np.full(n, n_intruders, np.int64),
        "mean_lift": mean_lift.astype(np.float64),
        "action_clipped": clipped.astype(bool),
        "rewards": {k: v.astype(np.float64) for k, v in terms.items()},
    }


def info_row(cycle: np.ndarray, summary: np.ndarray, lacey: np.ndarray, n_intruders: int,
             mean_lift: np.ndarray, clipped: np.ndarray, terms: dict[str, np.ndarray],
             i: int) -> dict[str, Any]:  # fmt: skip
    """Lattice ``i``'s ``info`` as Python scalars: ``info_of(info_arrays(...), i)`` without
    building the arrays (a single env's step; tests/test_env.py checks that the two agree)."""
    return {
        "cycle": int(cycle[i]),
        "segregation_index": float(summary[i, S_INDEX]),
        "lacey_index": float(lacey[i]),
        "intruders_at_surface": int(summary[i, N_UP]),
        "n_intruders": int(n_intruders),
        "mean_lift": float(mean_lift[i]),
        "action_clipped": bool(clipped[i]),
        "rewards": {k: float(v[i]) for k, v in terms.items()},
    }


def info_of(info: dict[str, Any], i: int) -> dict[str, Any]:
    """Lattice ``i``'s info as Python scalars (what a single env returns)."""
    out: dict[str, Any] = {}
    for key, value in info.items():
        if isinstance(value, dict):
            out[key] = info_of(value, i)
        else:  # a numpy scalar as its Python value; an object array's entry as it is
            out[key] = value[i].item() if isinstance(value[i], np.generic) else value[i]
    return out


def info_list(info: dict[str, Any], n: int) -> list[dict[str, Any]]:
    """``[info_of(info, i) for i in range(n)]`` for an info of 1-D numeric (or Python-object)
    arrays and nested dicts, as the native vector env's ``advance`` returns: one ``tolist``
    per key instead of a numpy scalar per key and env (SB3's ``VecEnv`` hands on a dict per
    env, every step). An object array holding numpy scalars keeps them as they are."""
    columns = {k: info_list(v, n) if isinstance(v, dict) else v.tolist() for k, v in info.items()}
    return [{k: column[i] for k, column in columns.items()} for i in range(n)]
