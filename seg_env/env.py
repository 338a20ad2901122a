"""The Gymnasium environment: one tapping cycle per step, the lift profile as the action."""

from __future__ import annotations

import copy
from collections import OrderedDict
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from seg_env import metrics, render
from seg_env.codes import SMALL, SPECIES_VOID, WALL
from seg_env.engine import Simulation
from seg_env.engine.measures import BedMeter
from seg_env.engine.rng import seed_stream
from seg_env.scenario import Scenario, load_scenario

TASKS = ("mixing", "separation")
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


class VibratoryBedEnv(gym.Env):
    """Control the tapping of a granular bed, one cycle at a time.

    ## Description

    A 2-D container of small particles and larger intruders is tapped: each cycle the bed is
    lifted by a profile of whole rows across the width and falls back (the cellular automaton
    of `docs/model.md`). Repeated tapping makes the intruders rise to the surface (the Brazil
    nut effect). The agent chooses the lift profile of each cycle.

    - **VibratoryMixing-v0** (`task="mixing"`): keep the bed mixed while the vibration runs. It
      starts as the paper's experiments do: 16 medium intruders on the floor under 800 small
      particles (`mixing_medium`), and a mean lift of at least `min_mean_lift` rows is always
      applied (the process must keep vibrating).
    - **VibratorySeparation-v0** (`task="separation"`): bring every intruder to the surface with
      as little lift as possible (`fig14_medium`: 4 medium intruders on the floor).

    ## Action Space

    `continuous`: `Box(-1, 1, (n_zones,), float32)`; `discrete`:
    `MultiDiscrete([max_lift + 1] * n_zones)`. Value `a` of zone `k` commands a lift of
    `(a + 1) / 2 * max_lift` rows (continuous) or `a` rows (discrete) at the zone's centre
    column. The commanded lifts are interpolated linearly across the columns (flat beyond the
    outer zone centres), multiplied by the container's wall-friction attenuation (a property of
    the scenario: the agent can compensate for it but not remove it), raised by a uniform amount
    when their mean is below `min_mean_lift`, clipped to `[0, max_lift]` and rounded to whole
    rows (half up) once, at the end. Finite values outside the space are clipped (Gymnasium's
    convention) and `info["action_clipped"]` is True; a wrong shape, a non-numeric type or a
    non-finite value is a `ValueError`.

    ## Observation Space

    `obs="features"`: `Box(float32)` of length `n_zones * (1 + n_bands) + 3`:

    | index | observation | unit | min | max |
    | --- | --- | --- | --- | --- |
    | `0 .. n_zones-1` | mean free-surface height per zone | rows / (H + headroom) | 0 | 1 |
    | next `n_zones * n_bands` | intruder share of cells, per zone and depth band | 1 | 0 | 1 |
    | `-3` | mean intruder centre height | rows / (H + headroom) | 0 | 1 |
    | `-2` | segregation index S, clipped | 1 | -1 | 1 |
    | `-1` | cycle / `horizon`, clipped | 1 | 0 | 1 |

    Heights are counted from the floor in rows; H is the container's inner height. The depth
    bands split each column from the floor to its free surface into `n_bands` equal parts
    (floor band first); a zone's value is the intruder share of the particle cells in that band
    over the zone's columns. S = (<z>_intruders - <z>_small) / bed height.

    `obs="image"`: `Box(0, 255, (3, H, W), uint8)`, channel-first occupancy of the whole grid
    (walls and headroom included, floor at the bottom row): small particles, intruders, walls
    (255 where present). Usable by SB3's `CnnPolicy`.

    `obs="surface"`: `Box(float32)` of shape `(2 * width,)`: what a camera above the container
    sees (the paper's photographs): first the free-surface height of each inner column in grid
    rows / (height + headroom), in [0, 1]; then the species id visible at its top (0 for an
    empty column, 1 small, 2 medium, 3 large, ...), in [0, max species id].

    ## Rewards

    Per step, the sum of the terms in `info["rewards"]`:

    - mixing: `segregation = -|S|` and `energy = -energy_cost * E`;
    - separation: `progress = P_t - P_{t-1}`, with P the mean over intruders of their centre
      height divided by the bed height, and `energy = -energy_cost * E`.

    E is the mass-weighted mean lift of the cycle (each column's lift weighted by the particle
    cells in it) divided by `max_lift`, in [0, 1].

    ## Starting State

    A settled bed drawn from a bank of `bank_size` beds of the scenario (each made once per
    process by the scenario's `initial` method and cached), with the lattice's random stream
    seeded from the env's `np_random`. `reset(options={"scenario": ...})` switches to another
    scenario with the same container; `reset(options={"state": env.get_state()})` restores a
    saved state exactly (the bed, the random streams, the reward memory). Under
    `gymnasium.make`, the `TimeLimit` wrapper's step count starts again at 0 on any reset, a
    restored one included; the cycle count in the observation and `info` does not.

    ## Episode End

    Separation terminates when every intruder is at the surface (T_all). Both tasks are
    truncated after `max_episode_steps` = 200 cycles by the registered `TimeLimit`.

    ## Arguments

    `scenario` (bundled name, YAML path, mapping or Scenario), `task` ("mixing" | "separation"),
    `n_zones` (5), `max_lift` (5 rows, at most the headroom), `min_mean_lift` (rows; 1.0 for
    mixing, 0 for separation), `energy_cost` (0.1 mixing, 0.002 separation), `obs` ("features" |
    "image" | "surface"), `action` ("continuous" | "discrete"), `render_mode` ("rgb_array" |
    "ansi" | "human"), `horizon` (200, cycles of the cycle-fraction feature), `n_bands` (3),
    `bank_size` (16).

    ## Version History

    - v0: initial version.
    """

    metadata = {"render_modes": ["rgb_array", "ansi", "human"], "render_fps": 10}

    def __init__(
        self,
        scenario: Any = None,
        task: str = "mixing",
        n_zones: int = 5,
        max_lift: int = 5,
        min_mean_lift: float | None = None,
        energy_cost: float | None = None,
        obs: str = "features",
        action: str = "continuous",
        render_mode: str | None = None,
        horizon: int = 200,
        n_bands: int = 3,
        bank_size: int = 16,
    ) -> None:
        if task not in TASKS:
            raise ValueError(f"task: got {task!r}, expected one of {TASKS}")
        if scenario is None:
            scenario = "mixing_medium" if task == "mixing" else "fig14_medium"
        self.scenario = load_scenario(scenario)
        box = self.scenario.container
        self.task = task
        self.n_zones = _positive_int("n_zones", n_zones, box.width)
        self.max_lift = _positive_int("max_lift", max_lift, box.headroom)
        if min_mean_lift is None:
            min_mean_lift = 1.0 if task == "mixing" else 0.0
        if not _is_number(min_mean_lift) or not 0.0 <= float(min_mean_lift) <= self.max_lift:
            raise ValueError(
                f"min_mean_lift: got {min_mean_lift!r}, expected rows in [0, {self.max_lift}]"
            )
        self.min_mean_lift = float(min_mean_lift)
        if energy_cost is None:
            energy_cost = 0.1 if task == "mixing" else 0.002  # see docs/benchmarks.md
        if not _is_number(energy_cost) or not np.isfinite(energy_cost) or energy_cost < 0:
            raise ValueError(f"energy_cost: got {energy_cost!r}, expected a number >= 0")
        self.energy_cost = float(energy_cost)
        if obs not in OBS_MODES:
            raise ValueError(f"obs: got {obs!r}, expected one of {OBS_MODES}")
        if action not in ACTION_MODES:
            raise ValueError(f"action: got {action!r}, expected one of {ACTION_MODES}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode: got {render_mode!r}, expected one of "
                f"{self.metadata['render_modes']} or None"
            )
        self.obs_mode = obs
        self.action_mode = action
        self.render_mode = render_mode
        self.horizon = _positive_int("horizon", horizon, 10**9)
        self.n_bands = _positive_int("n_bands", n_bands, 64)
        self.bank_size = _positive_int("bank_size", bank_size, 10**6)

        width = box.width
        self._rows = box.height + box.headroom  # normaliser of heights
        centres = (np.arange(self.n_zones) + 0.5) * width / self.n_zones - 0.5
        self._zone_centres = centres
        self._columns = np.arange(width, dtype=np.float64)
        self._zone_of_column = np.minimum((np.arange(width) * self.n_zones) // width,
                                          self.n_zones - 1)  # fmt: skip
        self._attenuation = box.profile.attenuation(width)
        if action == "continuous":
            self.action_space = spaces.Box(-1.0, 1.0, (self.n_zones,), np.float32)
        else:
            self.action_space = spaces.MultiDiscrete([self.max_lift + 1] * self.n_zones)
        self._sim = Simulation(self.scenario, seed=0)
        self._species = self._sim.snapshot()["particle_species"]
        self._intruders = np.flatnonzero(self._species != SMALL)
        self._n_species = int(self._species.max())
        self._meter = self._make_meter()
        self.observation_space = self._make_observation_space()
        self._progress = 0.0
        self._window = None

    # ------------------------------------------------------------------ spaces

    def _make_observation_space(self) -> spaces.Box:
        if self.obs_mode == "features":
            n = self.n_zones * (1 + self.n_bands) + 3
            low = np.zeros(n, np.float32)
            high = np.ones(n, np.float32)
            low[-2] = -1.0
            return spaces.Box(low, high, (n,), np.float32)
        if self.obs_mode == "image":
            h, w = self._sim.state.owner.shape
            return spaces.Box(0, 255, (3, h, w), np.uint8)
        width = self.scenario.container.width
        high = np.ones(2 * width, np.float32)
        high[width:] = self._n_species
        return spaces.Box(np.zeros(2 * width, np.float32), high, (2 * width,), np.float32)

    # ------------------------------------------------------------------ the action

    def lift_from_action(self, action: Any) -> tuple[np.ndarray, bool]:
        """The lift per inner column (int64 rows) for an action, and whether it was clipped."""
        arr = np.asarray(action)
        if arr.shape != (self.n_zones,):
            raise ValueError(f"action: got shape {arr.shape}, expected ({self.n_zones},)")
        if arr.dtype.kind not in "iuf" or arr.dtype == np.bool_:
            raise ValueError(f"action: got dtype {arr.dtype}, expected numbers")
        arr = arr.astype(np.float64)
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"action: got {arr.tolist()}, expected finite values")
        lift, clipped = self.lift_rows(arr[None])
        return lift[0], bool(clipped[0])

    def lift_rows(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The action pipeline on validated, finite float64 actions ``(n, n_zones)``: lifts
        ``(n, width)`` int64 and, per row, whether it was clipped (the vector env shares it)."""
        if self.action_mode == "continuous":
            clipped = np.clip(actions, -1.0, 1.0)
            commanded = (clipped + 1.0) / 2.0 * self.max_lift
        else:
            clipped = np.clip(np.floor(actions), 0, self.max_lift)
            commanded = clipped
        was_clipped = np.any(clipped != actions, axis=1)
        lifts = np.empty((actions.shape[0], self._columns.size), np.int64)
        for i, row in enumerate(commanded):
            profile = np.interp(self._columns, self._zone_centres, row) * self._attenuation
            mean = profile.mean()
            if mean < self.min_mean_lift:
                profile = profile + (self.min_mean_lift - mean)
            profile = np.clip(profile, 0.0, self.max_lift)
            lifts[i] = np.floor(profile + 0.5)
        return lifts, was_clipped

    # ------------------------------------------------------------------ Gymnasium API

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - {"scenario", "state"}
        if unknown:
            raise ValueError(f"options: got {sorted(unknown)}, expected 'scenario' or 'state'")
        if "scenario" in options:
            self._switch_scenario(load_scenario(options["scenario"]))
        if "state" in options:
            self.set_state(options["state"])
        else:
            bed = int(self.np_random.integers(self.bank_size))
            self._sim.set_state(starting_state(self.scenario, bed))
            stream_seed = int(self.np_random.integers(2**63 - 1))
            self._sim.state.rng[:] = seed_stream(stream_seed)
            self._measure()
        m = self._measures
        if "state" not in options:
            self._progress = self._intruder_progress()
        zero = {"segregation": 0.0, "energy": 0.0} if self.task == "mixing" else {
            "progress": 0.0, "energy": 0.0}  # fmt: skip
        return self._observation(m), self._info(0.0, False, zero)

    def step(self, action: Any) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        lift, clipped = self.lift_from_action(action)
        cells = self._measures.column_cells  # the bed before the lift
        mean_lift = float(np.dot(cells, lift) / max(cells.sum(), 1))
        self._sim.run_cycle(lift)
        energy = -self.energy_cost * mean_lift / self.max_lift
        m = self._measure()
        if self.task == "mixing":
            terms = {"segregation": -abs(self._s), "energy": energy}
            terminated = False
        else:
            progress = self._intruder_progress()
            terms = {"progress": progress - self._progress, "energy": energy}
            self._progress = progress
            terminated = bool(self._at_top.all())
        reward = float(sum(terms.values()))
        obs = self._observation(m)
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, False, self._info(mean_lift, clipped, terms)

    def render(self) -> np.ndarray | str | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; set one in make()")
            return None
        snap = self._sim.snapshot()
        if self.render_mode == "ansi":
            return render.text(snap)
        image = render.frame(snap)
        if self.render_mode == "rgb_array":
            return image
        return self._show(image)

    def close(self) -> None:
        if self._window is not None:
            import pygame

            pygame.display.quit()
            pygame.quit()
            self._window = None

    # ------------------------------------------------------------------ state

    def get_state(self) -> dict[str, Any]:
        """Everything needed to continue this episode exactly (engine, RNG, reward memory)."""
        return {
            "engine": self._sim.get_state(),
            "np_random": copy.deepcopy(self.np_random.bit_generator.state),
            "progress": self._progress,
            "scenario": self.scenario.name,
        }

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a state from :meth:`get_state`."""
        keys = ("engine", "np_random", "progress", "scenario")
        if not isinstance(state, dict) or any(k not in state for k in keys):
            raise ValueError(f"state: expected a dict from get_state() with the keys {keys}")
        if state.get("scenario") != self.scenario.name:
            raise ValueError(
                f"state: got scenario {state.get('scenario')!r}, expected {self.scenario.name!r}"
            )
        self._sim.set_state(state["engine"])
        self.np_random.bit_generator.state = copy.deepcopy(state["np_random"])
        self._progress = float(state["progress"])
        self._measure()

    def snapshot(self) -> dict[str, Any]:
        """The engine's snapshot of the bed (see :meth:`Simulation.snapshot`)."""
        return self._sim.snapshot()

    @property
    def simulation(self) -> Simulation:
        """The underlying engine."""
        return self._sim

    # ------------------------------------------------------------------ internals

    def _switch_scenario(self, scenario: Scenario) -> None:
        old, new = self.scenario.container, scenario.container
        same = (old.width, old.height, old.headroom) == (new.width, new.height, new.headroom)
        if not same:
            raise ValueError(
                f"options['scenario']: got a {new.width} x {new.height} (+{new.headroom}) "
                f"container, expected {old.width} x {old.height} (+{old.headroom}) (the spaces)"
            )
        sim = Simulation(scenario, seed=0)
        species = sim.snapshot()["particle_species"]
        if self.obs_mode == "surface" and species.max() > self._n_species:
            raise ValueError("options['scenario']: more species than the observation space")
        self.scenario = scenario
        self._sim = sim
        self._species = species
        self._intruders = np.flatnonzero(species != SMALL)
        self._attenuation = scenario.container.profile.attenuation(new.width)
        self._meter = self._make_meter()

    def _make_meter(self) -> BedMeter:
        box = self.scenario.container
        bin_size = 2 * metrics.intruder_diameter(self._sim.snapshot())
        return BedMeter(self._species, box.width, box.height + box.headroom, self.n_zones,
                        self.n_bands, bin_size)  # fmt: skip

    def _measure(self):
        """Measure the bed now; keeps S and the intruders at the surface for the step."""
        state = self._sim.state
        self._measures = m = self._meter.measure(state.owner, state.centre)
        self._s = self._meter.segregation_index(state.centre, m)
        self._at_top = self._meter.at_surface(m)
        return m

    def _intruder_progress(self) -> float:
        if self._intruders.size == 0:
            return 0.0
        z = self._sim.state.centre[self._intruders, 0].astype(np.float64) - 1.0
        return float(np.mean(z) / max(float(self._measures.surface.mean()), 1.0))

    def _observation(self, m) -> np.ndarray:
        if self.obs_mode == "image":
            owner = self._sim.state.owner[::-1]  # floor at the bottom row
            species = np.where(owner >= 0, self._species[np.maximum(owner, 0)], SPECIES_VOID)
            image = (
                np.stack([species == SMALL, species > SMALL, owner == WALL]).astype(np.uint8) * 255
            )
            return np.ascontiguousarray(image)
        if self.obs_mode == "surface":
            top = np.where(
                m.top_owner >= 0, self._species[np.maximum(m.top_owner, 0)], SPECIES_VOID
            )
            return np.concatenate([m.surface / self._rows, top]).astype(np.float32)
        per_zone = np.bincount(self._zone_of_column, minlength=self.n_zones)
        zones = np.bincount(self._zone_of_column, weights=m.surface, minlength=self.n_zones)
        zones = zones / per_zone / self._rows
        bands = m.band_intruder / np.maximum(m.band_total, 1)
        z = self._sim.state.centre[self._intruders, 0] - 1.0
        mean_z = z.mean() / self._rows if self._intruders.size else 0.0
        s = 0.0 if not np.isfinite(self._s) else float(np.clip(self._s, -1.0, 1.0))
        cycle = min(self._sim.cycle / self.horizon, 1.0)
        out = np.concatenate([zones, bands, [mean_z, s, cycle]])
        return np.clip(out, self.observation_space.low, self.observation_space.high).astype(
            np.float32
        )

    def _info(self, mean_lift: float, clipped: bool, terms: dict) -> dict[str, Any]:
        return {
            "cycle": self._sim.cycle,
            "segregation_index": self._s,
            "lacey_index": self._meter.lacey_index(self._measures),
            "intruders_at_surface": int(self._at_top.sum()),
            "n_intruders": int(self._intruders.size),
            "mean_lift": mean_lift,
            "action_clipped": clipped,
            "rewards": dict(terms),
        }

    def _show(self, image: np.ndarray) -> None:
        try:
            import pygame
        except ImportError as err:
            raise gym.error.DependencyNotInstalled(
                'render_mode="human" needs pygame: pip install "seg_env[human]"'
            ) from err
        if self._window is None:
            pygame.display.init()  # the display only: no audio device is needed
            self._window = pygame.display.set_mode(image.shape[1::-1])
            self._clock = pygame.time.Clock()
        surface = pygame.surfarray.make_surface(np.transpose(image, (1, 0, 2)))
        self._window.blit(surface, (0, 0))
        pygame.event.pump()
        pygame.display.update()
        self._clock.tick(self.metadata["render_fps"])
        return None


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)


def _positive_int(name: str, value: Any, maximum: int) -> int:
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, np.integer))
        or not (1 <= value <= maximum)
    ):
        raise ValueError(f"{name}: got {value!r}, expected an integer in [1, {maximum}]")
    return int(value)
