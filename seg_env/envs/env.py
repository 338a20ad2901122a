"""The Gymnasium environment: one tapping cycle per step, the lift profile as the action."""

from __future__ import annotations

import copy
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from seg_env import render
from seg_env.envs.beds import (
    BedBatch,
    TaskAttributes,
    build_beds,
    check_env_state,
    draw_start,
    env_state,
    load_rules,
    starting_state,
    with_overrides,
)
from seg_env.envs.randomize import generator_from, generator_state, next_generator, parse_randomize
from seg_env.envs.task import INFO_KEYS, total_reward
from seg_env.scenario import Scenario, load_scenario

__all__ = ["INFO_KEYS", "VibratoryBedEnv", "starting_state"]


class VibratoryBedEnv(TaskAttributes, gym.Env):
    """Control the tapping of a granular bed, one cycle at a time.

    ## Description

    A 2-D container of small particles and larger intruders is tapped: each cycle the bed is
    lifted by a profile of whole rows across the width and falls back (the cellular automaton
    of `docs/model.md`). Repeated tapping makes the intruders rise to the surface (the Brazil
    nut effect). The agent chooses the lift profile of each cycle.

    - **VibratoryMixing-v1** (`task="mixing"`): keep the bed mixed while the vibration runs. It
      starts as the paper's experiments do: 16 medium intruders on the floor under 800 small
      particles (`mixing_medium`), and a mean lift of at least `min_mean_lift` rows is always
      applied (the process must keep vibrating).
    - **VibratorySeparation-v1** (`task="separation"`): bring every intruder to the surface,
      soon, with little lift (`fig14_medium`: 4 medium intruders on the floor).

    Each task's parameters are a frozen :class:`seg_env.envs.task.TaskParams` with per-task
    defaults (`seg_env.envs.task.TASKS`); the keyword arguments below override them.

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

    Per step, the sum of the terms in `info["rewards"]` (`seg_env.envs.task` says why):

    - mixing: `segregation = -segregation_weight * |S|` and `energy = -energy_cost * E`;
    - separation: `time = -time_cost` per cycle until T_all, `energy = -energy_cost * E` and
      `progress = progress_weight * (Phi' - Phi)`, a potential-based shaping term whose
      potential Phi (minus the intruders' mean burial, 0 when all are up) adds only a
      constant of the start bed to an episode that reaches T_all.

    E is the mass-weighted mean lift of the cycle (each column's lift weighted by the particle
    cells in it) divided by `max_lift`, in [0, 1]. Defaults: mixing `energy_cost` 0.1;
    separation `time_cost` 1, `energy_cost` 0.05, `progress_weight` 20.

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
    truncated after `max_episode_steps` = `horizon` = 200 cycles by the registered `TimeLimit`.

    ## Arguments

    `scenario` (bundled name, YAML path, mapping or Scenario; default the task's),
    `task` ("mixing" | "separation"), `obs` ("features" | "image" | "surface"), `action`
    ("continuous" | "discrete"), `render_mode` ("rgb_array" | "ansi" | "human"), `bank_size`
    (16), and the task parameters (`None` keeps the task's default): `n_zones` (5),
    `max_lift` (5 rows, at most the headroom), `min_mean_lift` (rows; 1 mixing, 0
    separation), `energy_cost`, `time_cost`, `segregation_weight`, `progress_weight`,
    `horizon` (200: the scale of the cycle feature; the time limit is `gym.make`'s
    `max_episode_steps`, registered as 200), `n_bands` (3). `dynamics` and `profile`: fields
    over the scenario's rules. `randomize` (a mapping or a YAML path, default None): the
    distributions of rule parameters drawn at every reset (`seg_env.envs.randomize`; the
    values drawn are in the reset's `info["randomized"]`, and the start bed is the one the env
    without it draws).

    ## Version History

    - v1 (pinned by `tests/test_versions.py` since 0.2.0): `dynamics.intruder_lag` is an
      option, off by default, so v1 is unchanged bit for bit; the envs take `dynamics=` and
      `profile=` overrides of the scenario's. 0.4.0 adds `randomize=`, `set_rules` and
      `get_state()["rules"]`; unused, they leave v1 unchanged bit for bit.

    Changes made under v1 before versions were pinned (``tests/test_versions.py`` pins them
    now), newest first:

    - v1: `dynamics.max_speed` defaults to 3000 rows (was 8): a fall's
      speed has no cap inside a container, as a glass bead's air drag binds only after metres
      (docs/model.md, `max_speed`); poured beds change, so episodes of the same seed differ
      from earlier v1 releases.
    - v1: the lift moves the bed up as a whole: a particle whose target
      holds one not yet lifted waits for it, so a uniform lift is a translation of a bed with
      intruders too (the top-down order alone left the grains beside an intruder's lower
      flank behind; docs/model.md, The lift as a translation): the default dynamics change, so
      episodes of the same seed differ from earlier v1 releases.
    - v1: `dynamics.friction` defaults to 0 (was 0.2), set against the
      DEM's rebound of a grain dropped on a crystal (docs/model.md, Knobs): the default
      dynamics change, so episodes of the same seed differ from earlier v1 releases.
    - v1: `dynamics.fall` accepts a third experimental update,
      `unzip`, the rigid fall started from the bottom up (docs/model.md); the default,
      `rigid`, and the other updates are unchanged bit for bit.
    - v1: `dynamics.fall` accepts two experimental updates,
      `lowest_first` and `synchronous_drop` (docs/model.md); the default, `rigid`, and so
      the default dynamics, are unchanged bit for bit.
    - v1: `dynamics.fall_jitter` is removed (it was 0, off, by default,
      so the default dynamics are unchanged bit for bit; a scenario naming it is refused).
    - v1: surface flow (a held grain or disk on a slope steeper than
      `dynamics.angle_of_repose`, 24 degrees, rolls down it; docs/model.md, Surface flow).
    - v1: the task written once (`seg_env.envs.task`, `TaskParams`); separation's reward is a cost
      per cycle until T_all plus energy, with potential-based shaping (v0 paid for the mean
      intruder height, so a policy that never finished could outscore a fast one); the reward
      terms are `time`, `energy`, `progress`. The engine gains even lifts,
      the rigid fall's straight drop, disk support: docs/model.md). `get_state()` holds
      `potential` (was `progress`); the `simulation` property is gone (`snapshot()`,
      `get_state()` and `cycle` remain).
    - v0: initial version (retired).
    """

    metadata = {"render_modes": ["rgb_array", "ansi", "human"], "render_fps": 10}

    def __init__(
        self,
        scenario: Any = None,
        task: str = "mixing",
        n_zones: int | None = None,
        max_lift: int | None = None,
        min_mean_lift: float | None = None,
        energy_cost: float | None = None,
        obs: str = "features",
        action: str = "continuous",
        render_mode: str | None = None,
        horizon: int | None = None,
        n_bands: int | None = None,
        bank_size: int = 16,
        time_cost: float | None = None,
        segregation_weight: float | None = None,
        progress_weight: float | None = None,
        dynamics: dict[str, Any] | None = None,
        profile: dict[str, Any] | None = None,
        randomize: dict[str, Any] | str | None = None,
    ) -> None:
        self.beds = build_beds(
            1, scenario, task, obs, action, render_mode, self.metadata["render_modes"],
            bank_size, dynamics, profile, n_zones=n_zones, max_lift=max_lift,
            min_mean_lift=min_mean_lift, energy_cost=energy_cost, horizon=horizon,
            n_bands=n_bands, time_cost=time_cost,
            segregation_weight=segregation_weight, progress_weight=progress_weight,
        )  # fmt: skip
        self.randomize = parse_randomize(randomize, self.scenario.dynamics,
                                         self.scenario.container.profile)  # fmt: skip
        self._rules_rng: np.random.Generator | None = None
        self.render_mode = render_mode
        self.action_space = self.beds.action_space()
        self.observation_space = self.beds.observation_space()
        self._window = None

    @property
    def cycle(self) -> int:
        """Cycles the bed has run."""
        return self.beds.cycle(0)

    # ------------------------------------------------------------------ the action

    def lift_from_action(self, action: Any) -> tuple[np.ndarray, bool]:
        """The lift per inner column (int64 rows) for an action, and whether it was clipped."""
        arr = np.asarray(action)
        if arr.shape != (self.n_zones,):
            raise ValueError(f"action: got shape {arr.shape}, expected ({self.n_zones},)")
        lifts, clipped = self.beds.lifts_of(arr[None])
        return lifts[0], bool(clipped[0])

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
            info = self.beds.info(0)
            if self.randomize is not None:  # the restored rules, as a reset's draws are told
                info["randomized"] = self.randomize.values_of(*self.beds.rules(0))
            return self.beds.observations()[0], info
        bed, stream = draw_start(self.np_random, self.bank_size)
        self.beds.load(0, starting_state(self.scenario, bed), stream)
        info = self.beds.info(0)
        if self.randomize is not None:
            self._rules_rng = next_generator(self._rules_rng, seed)
            drawn = self.randomize.draw(self._rules_rng)
            self.beds.set_overrides(0, drawn["dynamics"], drawn["profile"])
            info["randomized"] = drawn
        return self.beds.observations()[0], info

    def step(self, action: Any) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        arr = np.asarray(action)
        if arr.shape != (self.n_zones,):
            raise ValueError(f"action: got shape {arr.shape}, expected ({self.n_zones},)")
        terms, ended = self.beds.step(arr[None], name="action")
        obs = self.beds.observations()[0]
        info = self.beds.info(0, terms)
        if self.render_mode == "human":
            self.render()
        return obs, float(total_reward(terms)[0]), bool(ended[0]), False, info

    def render(self) -> np.ndarray | str | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; set one in make()")
            return None
        snap = self.snapshot()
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

    def set_rules(self, dynamics: dict[str, Any] | None = None,
                  profile: dict[str, Any] | None = None) -> None:  # fmt: skip
        """Give the env rule parameters of its own from its next step on, kept across resets:
        ``dynamics`` and ``profile`` are fields over the env's scenario (as the env's keyword
        arguments take them; ``None``: the scenario's own). Only the rules change: a reset's
        start bed is still poured under the scenario's rules, and the observation and action
        spaces stay. ``get_state`` carries them, so a fork or ``set_state`` takes them along.
        An env with ``randomize`` sets its rules afresh at every reset (the scenario's, with
        the draws), and a switch of scenario takes the new scenario's.
        """
        self.beds.set_overrides(0, dynamics, profile)

    def get_state(self) -> dict[str, Any]:
        """Everything needed to continue this episode exactly: the engine state, the env's
        ``np_random``, the reward memory (``potential``), its rules and the generator of its
        ``randomize`` draws (so the next unseeded reset draws what it would have). The native
        vector env's ``get_state(i)`` returns the same form, and either env's ``set_state``
        takes it."""
        return env_state(self.beds, 0, self.np_random.bit_generator.state,
                         generator_state(self._rules_rng))  # fmt: skip

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a state from :meth:`get_state`."""
        check_env_state(state, self.scenario)
        self.beds.load(0, state["engine"], potential=float(state["potential"]))
        load_rules(self.beds, 0, state)
        self.np_random.bit_generator.state = copy.deepcopy(state["np_random"])
        if "rules_rng" in state:  # the randomize draws go on as they would have
            self._rules_rng = generator_from(state["rules_rng"])

    def snapshot(self) -> dict[str, Any]:
        """The engine's snapshot of the bed (see :meth:`Simulation.snapshot`)."""
        return self.beds.snapshot(0)

    # ------------------------------------------------------------------ internals

    def _switch_scenario(self, scenario: Scenario) -> None:
        old, new = self.scenario.container, scenario.container
        same = (old.width, old.height, old.headroom) == (new.width, new.height, new.headroom)
        if not same:
            raise ValueError(
                f"options['scenario']: got a {new.width} x {new.height} (+{new.headroom}) "
                f"container, expected {old.width} x {old.height} (+{old.headroom}) (the spaces)"
            )
        overrides = self.beds.overrides
        beds = BedBatch(with_overrides(scenario, *overrides), self.params, 1, self.obs_mode,
                        self.action_mode, self.bank_size)  # fmt: skip
        beds.overrides = overrides
        if self.obs_mode == "surface" and beds.layout.n_species > self.beds.layout.n_species:
            raise ValueError("options['scenario']: more species than the observation space")
        self.beds = beds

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
