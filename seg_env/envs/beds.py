"""`BedBatch`: N lattices of one scenario under one task, the state both envs are made of.

The single env (:class:`seg_env.envs.env.VibratoryBedEnv`) holds a batch of one, the native vector
env (:class:`seg_env.envs.vector.VibratoryBedVectorEnv`) a batch of N. The lattices' state and
scratch arrays are stacked on a leading axis; a step maps the actions to lifts, taps every
lattice and measures it in one numba call each, and evaluates the task
(:mod:`seg_env.envs.task`) for the whole batch. Neither env reads the other's members.
"""

from __future__ import annotations

import copy
import dataclasses
from collections import OrderedDict
from collections.abc import Mapping
from typing import Any

import numpy as np

from seg_env import metrics
from seg_env.engine import Simulation
from seg_env.engine.args import (
    SCRATCH_FIELDS,
    batch_parameters,
    kernel_args,
    set_batch_parameters,
)
from seg_env.engine.batch import tap_batch
from seg_env.engine.measures import BedMeasures
from seg_env.engine.rng import seed_stream
from seg_env.engine.simulation import snapshot_of
from seg_env.engine.state import STATE_FIELDS, checked_state, initial_lattice, particle_species
from seg_env.envs.task import (
    ACTION_MODES,
    OBS_MODES,
    POTENTIAL,
    TaskParams,
    action_space,
    check_actions,
    info_arrays,
    info_of,
    info_row,
    lifts_from_actions,
    measure_and_evaluate,
    n_features,
    observation_space,
    observe,
    reward_terms,
    task_layout,
    task_params,
    terminated,
    zero_terms,
)
from seg_env.scenario import Dynamics, FrictionProfile, Scenario, load_scenario

_BANK: OrderedDict[tuple, dict] = OrderedDict()  # (scenario, bed seed) -> settled start state
_BANK_LIMIT = 256


def starting_state(scenario: Scenario, bed_seed: int) -> dict:
    """The settled initial bed of ``scenario`` made with ``bed_seed`` (cached per process)."""
    key = (repr(scenario), bed_seed)
    if key not in _BANK:
        _BANK[key] = Simulation(scenario, seed=bed_seed).get_state()
        if len(_BANK) > _BANK_LIMIT:
            _BANK.popitem(last=False)
    _BANK.move_to_end(key)
    return _BANK[key]


def draw_start(np_random: np.random.Generator, bank_size: int) -> tuple[int, np.ndarray]:
    """What a reset draws from the env's ``np_random``: the bed of the bank and the seed of
    the lattice's random stream (returned as the stream's initial state)."""
    bed = int(np_random.integers(bank_size))
    return bed, seed_stream(int(np_random.integers(2**63 - 1)))


def with_overrides(scenario: Scenario, dynamics: Mapping[str, Any] | None,
                   profile: Mapping[str, Any] | None) -> Scenario:  # fmt: skip
    """``scenario`` with an env's ``dynamics`` and ``profile`` overrides (the fields of
    :class:`~seg_env.scenario.Dynamics` and :class:`~seg_env.scenario.FrictionProfile`): how a
    registered version pins its rules whatever the scenario files say."""
    for name, given, cls in (("dynamics", dynamics, Dynamics), ("profile", profile,
                                                                 FrictionProfile)):  # fmt: skip
        if given is None:
            continue
        if not isinstance(given, Mapping):
            raise ValueError(f"{name}: got {given!r}, expected a mapping of "
                             f"{cls.__name__} fields or None")  # fmt: skip
        unknown = set(given) - {f.name for f in dataclasses.fields(cls)}
        if unknown:
            raise ValueError(
                f"{name}: got {sorted(unknown)}, expected fields of "
                f"{cls.__name__}: {[f.name for f in dataclasses.fields(cls)]}"
            )
    if profile:
        scenario = scenario.with_profile(**profile)
    if dynamics:
        scenario = scenario.with_dynamics(**dynamics)
    return scenario


def build_beds(n: int, scenario: Any, task: str, obs: str, action: str,
               render_mode: str | None, render_modes: list[str], bank_size: int,
               dynamics: Mapping[str, Any] | None = None,
               profile: Mapping[str, Any] | None = None,
               **task_kwargs: Any) -> BedBatch:  # fmt: skip
    """The batch of ``n`` beds an env of these arguments steps, after checking them (a
    ValueError names the bad one); ``task_kwargs`` override the task's :class:`TaskParams`
    (``None`` keeps a default), ``dynamics`` and ``profile`` the scenario's
    (:func:`with_overrides`)."""
    params = task_params(task, **task_kwargs)
    if obs not in OBS_MODES:
        raise ValueError(f"obs: got {obs!r}, expected one of {OBS_MODES}")
    if action not in ACTION_MODES:
        raise ValueError(f"action: got {action!r}, expected one of {ACTION_MODES}")
    if render_mode is not None and render_mode not in render_modes:
        raise ValueError(f"render_mode: got {render_mode!r}, expected one of {render_modes} "
                         "or None")  # fmt: skip
    if (
        isinstance(bank_size, bool)
        or not isinstance(bank_size, (int, np.integer))
        or not (1 <= bank_size <= 10**6)
    ):
        raise ValueError(f"bank_size: got {bank_size!r}, expected an integer in [1, 1000000]")
    scenario = load_scenario(params.scenario if scenario is None else scenario)
    scenario = with_overrides(scenario, dynamics, profile)
    beds = BedBatch(scenario, params, n, obs, action, int(bank_size))
    beds.overrides = (dynamics, profile)
    return beds


class TaskAttributes:
    """The task's attributes that both envs expose, read from their ``beds``."""

    beds: BedBatch

    @property
    def params(self) -> TaskParams:
        return self.beds.params

    @property
    def task(self) -> str:
        return self.beds.params.name

    @property
    def scenario(self) -> Scenario:
        return self.beds.scenario

    @property
    def n_zones(self) -> int:
        return self.beds.params.n_zones

    @property
    def max_lift(self) -> int:
        return self.beds.params.max_lift

    @property
    def min_mean_lift(self) -> float:
        return self.beds.params.min_mean_lift

    @property
    def energy_cost(self) -> float:
        return self.beds.params.energy_cost

    @property
    def horizon(self) -> int:
        return self.beds.params.horizon

    @property
    def obs_mode(self) -> str:
        return self.beds.obs_mode

    @property
    def action_mode(self) -> str:
        return self.beds.action_mode

    @property
    def bank_size(self) -> int:
        return self.beds.bank_size


class BedBatch:
    """N lattices of ``scenario`` stepped and measured together for the task ``params``."""

    def __init__(self, scenario: Scenario, params: TaskParams, n: int, obs_mode: str,
                 action_mode: str, bank_size: int = 16) -> None:  # fmt: skip
        #: the env's ``dynamics`` and ``profile`` overrides, kept for a switched scenario
        self.overrides: tuple[Mapping[str, Any] | None, Mapping[str, Any] | None] = (None, None)
        state, work = initial_lattice(scenario, 0)
        self.scenario = scenario
        self.params = params
        self.n = n
        self.obs_mode = obs_mode
        self.action_mode = action_mode
        self.discrete = action_mode == "discrete"
        self.bank_size = bank_size
        species = particle_species(scenario)
        self.layout = task_layout(params, scenario, species)
        self.state = {k: np.repeat(getattr(state, k)[None], n, axis=0) for k in STATE_FIELDS}
        self.scratch = {k: np.repeat(getattr(work, k)[None], n, axis=0) for k in SCRATCH_FIELDS}
        lat, tab, _, scr = kernel_args(self.state, self.scratch, work.tables, scenario.dynamics)
        # each lattice's rules: its Dynamics and lift profile, the scenario's until set_rules
        self.dynamics: list[Dynamics] = [scenario.dynamics] * n
        self.profiles: list[FrictionProfile] = [scenario.container.profile] * n
        self.prm = batch_parameters(self.dynamics)
        self.attenuation = np.repeat(self.layout.attenuation[None], n, axis=0)
        self.args = (lat, tab, self.prm, scr)
        first = snapshot_of(state.owner, state.centre, species, 0)
        self.bin_size = 2 * metrics.intruder_diameter(first)
        box = scenario.container
        self.m = BedMeasures.empty(n, box.width, box.height + box.headroom, params.n_zones,
                                   params.n_bands, self.bin_size)  # fmt: skip
        self.summary = np.zeros((n, 4))
        self.at_top = np.zeros((n, self.layout.intruders.size), bool)
        self.features = np.zeros((n, n_features(params) if obs_mode == "features" else 0),
                                 np.float32)  # fmt: skip
        self.potential = np.zeros(n)  # the separation potential at the last observation
        self.lifts = np.zeros((n, box.width), np.int64)
        self.clipped = np.zeros(n, bool)
        self.mean_lift = np.zeros(n)
        self.stats = np.zeros((n, 5), np.int64)
        self._everyone = np.ones(n, bool)

    @property
    def n_intruders(self) -> int:
        return int(self.layout.intruders.size)

    # ------------------------------------------------------------------ loading

    def set_rules(self, rows: Any, dynamics: Dynamics | None = None,
                  profile: FrictionProfile | None = None) -> None:  # fmt: skip
        """Give the lattices ``rows`` (an index or an index array) their own rule parameters
        ``dynamics`` and lift profile ``profile`` (its shape and edge ratio: the attenuation of
        the actions' lift across the width); ``None`` keeps what they have. The start-bed
        bank stays the scenario's: a reset's bed is poured under the scenario's own rules."""
        picked = np.arange(self.n)[rows].reshape(-1)
        if dynamics is not None:
            if not isinstance(dynamics, Dynamics):
                raise ValueError(f"dynamics: got {dynamics!r}, expected a Dynamics")
            set_batch_parameters(self.prm, picked, dynamics)
            for i in picked:
                self.dynamics[i] = dynamics
        if profile is not None:
            if not isinstance(profile, FrictionProfile):
                raise ValueError(f"profile: got {profile!r}, expected a FrictionProfile")
            self.attenuation[picked] = profile.attenuation(self.layout.width)
            for i in picked:
                self.profiles[i] = profile

    def set_overrides(self, rows: Any, dynamics: Mapping[str, Any] | None = None,
                      profile: Mapping[str, Any] | None = None) -> None:  # fmt: skip
        """:meth:`set_rules` from fields over the batch's scenario (as an env's ``dynamics``
        and ``profile`` keyword arguments take them; ``None``: the scenario's own); a bad
        field or value is a ValueError that names it."""
        ruled = with_overrides(self.scenario, dynamics, profile)
        self.set_rules(rows, ruled.dynamics, ruled.container.profile)

    def rules(self, i: int) -> tuple[Dynamics, FrictionProfile]:
        """Lattice ``i``'s rule parameters and lift profile."""
        return self.dynamics[i], self.profiles[i]

    def load(self, rows: Any, engine_state: dict, stream: np.ndarray | None = None,
             potential: float | None = None) -> None:  # fmt: skip
        """Copy one engine state (from ``get_state``) into the lattices ``rows`` (an index or
        an index array: numpy broadcasts it, no loop), optionally with the stream state
        ``stream`` (one value, or one per row) and the reward memory ``potential`` (default:
        the loaded bed's own potential); then measure them."""
        arrays = checked_state(engine_state, {k: v[0] for k, v in self.state.items()})
        for key, value in arrays.items():
            self.state[key][rows] = value
        if stream is not None:
            values = np.asarray(stream, np.uint64).reshape(-1)
            self.state["rng"][rows, 0] = values if values.size > 1 else values[0]
        self.scratch["stamp"][rows] = 0  # forget the claims of earlier sub-steps
        mask = np.zeros(self.n, bool)
        mask[rows] = True
        self.refresh(mask)
        self.potential[rows] = self.summary[rows, POTENTIAL] if potential is None else potential

    # ------------------------------------------------------------------ stepping

    def step(self, actions: Any, mask: np.ndarray | None = None,
             name: str = "actions") -> tuple[dict, np.ndarray]:  # fmt: skip
        """One cycle of the lattices in ``mask`` (all by default) under ``actions``
        ``(n, n_zones)``; returns the reward terms and ``terminated`` of every lattice (the
        others' values are meaningless)."""
        p = self.params
        mask = self._everyone if mask is None else mask
        actions = check_actions(actions, self.n, p.n_zones, name)
        lifts_from_actions(actions, self.discrete, p.max_lift, self.layout.zone_centres,
                           self.attenuation, p.min_mean_lift, self.m.column_cells,
                           self.lifts, self.clipped, self.mean_lift)  # fmt: skip
        tap_batch(self.lifts, mask, self.stats, *self.args)
        self.refresh(mask)
        terms = reward_terms(p, self.summary, self.potential, self.mean_lift, mask)
        return terms, terminated(p, self.summary, self.n_intruders)

    def lifts_of(self, actions: Any, rows: Any = None) -> tuple[np.ndarray, np.ndarray]:
        """The lifts ``(k, W)`` and clipped flags that actions ``(k, n_zones)`` give on these
        beds' container (nothing is stepped), action ``j`` under the lift profile of lattice
        ``rows[j]`` (default: lattice ``j`` when ``k`` is the batch's size, else lattice 0)."""
        p = self.params
        arr = np.asarray(actions)
        k = arr.shape[0] if arr.ndim == 2 else -1
        arr = check_actions(arr, k, p.n_zones)
        if rows is None:
            rows = np.arange(k) if k == self.n else np.zeros(k, np.int64)
        lifts = np.zeros((k, self.layout.width), np.int64)
        clipped = np.zeros(k, bool)
        lifts_from_actions(arr, self.discrete, p.max_lift, self.layout.zone_centres,
                           self.attenuation[rows], p.min_mean_lift, np.zeros_like(lifts),
                           lifts, clipped, np.zeros(k))  # fmt: skip
        return lifts, clipped

    def refresh(self, mask: np.ndarray) -> None:
        """Measure the lattices in ``mask`` and evaluate the task on them."""
        m, lay = self.m, self.layout
        measure_and_evaluate(mask, self.state["owner"], self.state["centre"], lay.species,
                             lay.zone_of_column, self.params.n_zones, self.params.n_bands,
                             self.bin_size, m.surface, m.top_owner, m.band_total,
                             m.band_intruder, m.bin_total, m.bin_intruder, m.bin_particles,
                             m.column_cells, m.n_bins, m.lacey, lay.small, lay.intruders,
                             lay.zone_columns, float(lay.rows), self.state["counters"],
                             float(self.params.horizon), self.summary, self.at_top,
                             self.features)  # fmt: skip

    # ------------------------------------------------------------------ reading

    def action_space(self) -> Any:
        """One env's action space."""
        return action_space(self.params, self.action_mode)

    def observation_space(self) -> Any:
        """One env's observation space."""
        return observation_space(self.params, self.layout, self.obs_mode,
                                 self.state["owner"].shape[1:])  # fmt: skip

    def observations(self) -> np.ndarray:
        """The observation of every lattice, ``(n, ...)``."""
        return observe(self.obs_mode, self.layout, self.state["owner"], self.m.surface,
                       self.m.top_owner, self.features)  # fmt: skip

    def infos(self, terms: dict | None = None) -> dict[str, Any]:
        """``info`` of every lattice as arrays; ``terms=None``: the info of a reset (no lift,
        zero rewards)."""
        if terms is None:
            zero = np.zeros(self.n)
            return info_arrays(self.state["counters"][:, 0], self.summary, self.m.lacey,
                               self.n_intruders, zero, np.zeros(self.n, bool),
                               zero_terms(self.params, self.n))  # fmt: skip
        return info_arrays(self.state["counters"][:, 0], self.summary, self.m.lacey,
                           self.n_intruders, self.mean_lift, self.clipped, terms)  # fmt: skip

    def info(self, i: int, terms: dict | None = None) -> dict[str, Any]:
        """Lattice ``i``'s ``info`` as Python scalars (``info_of(self.infos(terms), i)``)."""
        if terms is None:
            return info_of(self.infos(), i)
        return info_row(self.state["counters"][:, 0], self.summary, self.m.lacey,
                        self.n_intruders, self.mean_lift, self.clipped, terms, i)  # fmt: skip

    def engine_state(self, i: int) -> dict[str, np.ndarray]:
        """A copy of lattice ``i``'s exact engine state (as ``Simulation.get_state``)."""
        return {k: v[i].copy() for k, v in self.state.items()}

    def snapshot(self, i: int) -> dict[str, Any]:
        """What lattice ``i`` shows (see :func:`seg_env.engine.simulation.snapshot_of`)."""
        return snapshot_of(self.state["owner"][i], self.state["centre"][i], self.layout.species,
                           int(self.state["counters"][i, 0]))  # fmt: skip

    def cycle(self, i: int) -> int:
        """Cycles lattice ``i`` has run."""
        return int(self.state["counters"][i, 0])


def env_state(batch: BedBatch, i: int, np_random_state: dict,
              rules_rng_state: dict | None = None) -> dict[str, Any]:  # fmt: skip
    """The saved state of env ``i`` of ``batch``: what ``get_state`` of either env returns
    (``rules_rng``: the state of the ``randomize`` draws' generator, ``None`` before one is
    made)."""
    return {
        "engine": batch.engine_state(i),
        "np_random": copy.deepcopy(np_random_state),
        "potential": float(batch.potential[i]),
        "scenario": batch.scenario.name,
        "rules": batch.rules(i),
        "rules_rng": copy.deepcopy(rules_rng_state),
    }


STATE_KEYS = ("engine", "np_random", "potential", "scenario")  # "rules" since 0.4.0, "rules_rng"


def load_rules(batch: BedBatch, rows: Any, state: dict[str, Any]) -> None:
    """The lattices ``rows`` take a saved state's rules (a state saved before they were kept:
    the scenario's)."""
    rules = state.get("rules", (batch.scenario.dynamics, batch.scenario.container.profile))
    batch.set_rules(rows, *rules)


def check_env_state(state: Any, scenario: Scenario) -> None:
    """A ValueError unless ``state`` is a saved env state of ``scenario``."""
    if not isinstance(state, dict) or any(k not in state for k in STATE_KEYS):
        raise ValueError(f"state: expected a dict from get_state() with the keys {STATE_KEYS}")
    if state["scenario"] != scenario.name:
        raise ValueError(f"state: got scenario {state['scenario']!r}, expected {scenario.name!r}")
    rules = state.get("rules", (Dynamics(), FrictionProfile()))
    if (not isinstance(rules, tuple) or len(rules) != 2 or not isinstance(rules[0], Dynamics)
            or not isinstance(rules[1], FrictionProfile)):  # fmt: skip
        raise ValueError(f"state['rules']: got {rules!r}, expected (Dynamics, FrictionProfile)")
    drawer = state.get("rules_rng")
    if drawer is not None and (not isinstance(drawer, dict)
                               or drawer.get("bit_generator") != "PCG64"):  # fmt: skip
        raise ValueError(f"state['rules_rng']: got {drawer!r}, expected None or the state of a "
                         "PCG64 generator (numpy's default_rng)")  # fmt: skip
