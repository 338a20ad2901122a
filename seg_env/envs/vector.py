"""A native batched VectorEnv: all lattices stepped in one parallel numba call.

`gymnasium.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")` builds
:class:`VibratoryBedVectorEnv`. Its N lattices are one :class:`seg_env.envs.beds.BedBatch` (the
single env is a batch of one), so a step maps the N actions to lifts, taps and measures every
bed in one call each, and evaluates the task (:mod:`seg_env.envs.task`) for the batch. With the
same seeds it gives bit for bit what `SyncVectorEnv` of the same envs gives, episode ends
included. Each env keeps its own `np_random`, seeded as a single env's `reset(seed=...)` seeds
it. Nothing here imports stable-baselines3: its `VecEnv` adapter is
`seg_env.agents.sb3.SB3VecEnv`.

Autoreset follows one of Gymnasium's three modes, chosen by ``autoreset_mode`` (a keyword of
`make_vec`, which passes a vector entry point its arguments; `metadata["autoreset_mode"]`
says which), each as `SyncVectorEnv(autoreset_mode=...)` gives it:
- `NEXT_STEP` (the default): the step after an episode ends resets that env and returns its
  first observation, with reward 0 and `terminated = truncated = False`;
- `SAME_STEP`: the step that ends an episode resets the env at once and returns the new
  episode's first observation; the last one is in `info["final_obs"]` and the last info in
  `info["final_info"]` (with their `_final_obs` / `_final_info` masks);
- `DISABLED`: nothing resets by itself; `reset(options={"reset_mask": mask})` resets the envs
  of `mask` alone, and stepping an env whose episode has ended is an error.

Episodes are truncated after `max_episode_steps` (by default the task's horizon, as the
registered `TimeLimit` does; `None` for no limit).

:meth:`VibratoryBedVectorEnv.fork` copies one saved state into any set of the lattices at
once, keeping the random stream (an exact clone, for oracles) or deriving a fresh one.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from seg_env import render
from seg_env.engine.rng import fork_streams
from seg_env.envs.beds import (
    TaskAttributes,
    build_beds,
    check_env_state,
    draw_start,
    env_state,
    load_rules,
    starting_state,
)
from seg_env.envs.randomize import generator_from, generator_state, next_generator, parse_randomize
from seg_env.envs.task import info_of, total_reward

TASK_KWARGS = ("n_zones", "max_lift", "min_mean_lift", "energy_cost", "horizon", "n_bands",
               "time_cost", "segregation_weight", "progress_weight")  # fmt: skip


class VibratoryBedVectorEnv(TaskAttributes, VectorEnv):
    """N envs of :class:`~seg_env.envs.env.VibratoryBedEnv`'s task stepped in one numba call.

    Takes the single env's keyword arguments (``render_mode`` "rgb_array" or "ansi").
    """

    metadata = {
        "autoreset_mode": AutoresetMode.NEXT_STEP,
        "render_modes": ["rgb_array", "ansi"],
        "render_fps": 10,
    }

    def __init__(self, num_envs: int = 1, max_episode_steps: int | str | None = "task",
                 scenario: Any = None, task: str = "mixing", obs: str = "features",
                 action: str = "continuous", render_mode: str | None = None,
                 bank_size: int = 16, dynamics: dict[str, Any] | None = None,
                 profile: dict[str, Any] | None = None,
                 autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
                 randomize: dict[str, Any] | str | None = None,
                 **task_kwargs: Any) -> None:  # fmt: skip
        try:
            self.autoreset_mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise ValueError(
                f"autoreset_mode: got {autoreset_mode!r}, expected one of "
                f"{[m.value for m in AutoresetMode]} (or a gymnasium.vector.AutoresetMode)"
            ) from None
        self.metadata = {**type(self).metadata, "autoreset_mode": self.autoreset_mode}
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs: got {num_envs!r}, expected a positive integer")
        if (
            max_episode_steps != "task"
            and max_episode_steps is not None
            and (
                isinstance(max_episode_steps, bool)
                or not isinstance(max_episode_steps, int)
                or max_episode_steps < 1
            )
        ):
            raise ValueError(
                f"max_episode_steps: got {max_episode_steps!r}, expected a positive integer, "
                "None (no limit) or 'task' (the task's horizon)"
            )
        unknown = set(task_kwargs) - set(TASK_KWARGS)
        if unknown:
            raise ValueError(f"keyword arguments: got {sorted(unknown)}, expected some of "
                             f"{TASK_KWARGS}")  # fmt: skip
        self.beds = build_beds(num_envs, scenario, task, obs, action, render_mode,
                               self.metadata["render_modes"], bank_size, dynamics, profile,
                               **task_kwargs)  # fmt: skip
        self.num_envs = num_envs
        if max_episode_steps == "task":
            max_episode_steps = self.beds.params.horizon
        self.max_episode_steps = max_episode_steps
        self.render_mode = render_mode
        self.single_action_space = self.beds.action_space()
        self.single_observation_space = self.beds.observation_space()
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        # each env's np_random, made at its first reset; a pending state (from fork or
        # set_state) replaces it at the env's next reset
        self._np_randoms: list[np.random.Generator | None] = [None] * num_envs
        self._pending = np.full(num_envs, None, object)
        self._elapsed = np.zeros(num_envs, np.int64)
        self._autoreset = np.zeros(num_envs, bool)
        # randomize: each env's generator of the rules' draws and its episode's values
        self.randomize = parse_randomize(randomize, self.scenario.dynamics,
                                         self.scenario.container.profile)  # fmt: skip
        self._rules_rngs: list[np.random.Generator | None] = [None] * num_envs
        self._drawn: list[dict | None] = [None] * num_envs

    @property
    def elapsed_steps(self) -> np.ndarray:
        """Each env's steps since its last reset or fork (a copy)."""
        return self._elapsed.copy()

    # ------------------------------------------------------------------ resets

    def _np_random(self, i: int, seed: int | None) -> np.random.Generator:
        """Env ``i``'s generator for a reset with ``seed``, as ``gym.Env.reset`` makes it."""
        if seed is not None or self._np_randoms[i] is None:
            self._np_randoms[i], _ = seeding.np_random(seed)
        pending, self._pending[i] = self._pending[i], None
        if seed is None and pending is not None:
            if isinstance(pending, dict):
                self._np_randoms[i].bit_generator.state = copy.deepcopy(pending)
            else:
                self._np_randoms[i] = np.random.default_rng(int(pending))
        return self._np_randoms[i]

    def reset_one(self, i: int, seed: int | None = None,
                  options: dict | None = None) -> tuple[np.ndarray, dict]:  # fmt: skip
        """Reset env ``i`` alone, as its own ``reset`` would; returns its obs and info (arrays
        of the whole batch are not touched for the others)."""
        self._restart(i, seed, options)
        info = info_of(self.beds.infos(), i)
        if self._drawn[i] is not None:
            info["randomized"] = self._drawn[i]
        return self.beds.observations()[i], info

    def _restart(self, i: int, seed: int | None = None, options: dict | None = None) -> None:
        """Reset env ``i``'s bed and episode (its observation and info not computed)."""
        options = dict(options or {})
        unknown = set(options) - {"state"}
        if unknown:
            raise ValueError(f"options: got {sorted(unknown)}, expected 'state' (a scenario "
                             "switch is not supported by the vector env)")  # fmt: skip
        rng = self._np_random(i, seed)
        self._drawn[i] = None
        if "state" in options:
            self.set_state(i, options["state"])
            if self.randomize is not None:  # the restored rules, as a reset's draws are told
                self._drawn[i] = self.randomize.values_of(*self.beds.rules(i))
        else:
            bed, stream = draw_start(rng, self.bank_size)
            self.beds.load(i, starting_state(self.scenario, bed), stream)
            if self.randomize is not None:
                self._rules_rngs[i] = next_generator(self._rules_rngs[i], seed)
                self._drawn[i] = self.randomize.draw(self._rules_rngs[i])
                self.beds.set_overrides(i, self._drawn[i]["dynamics"], self._drawn[i]["profile"])
        self._elapsed[i] = 0
        self._autoreset[i] = False

    def _with_drawn(self, info: dict[str, Any], rows: Any) -> dict[str, Any]:
        """``info`` with the rules drawn at the resets of ``rows`` (``info["randomized"]``),
        batched as `SyncVectorEnv` batches a reset's info."""
        for i in np.flatnonzero(rows):
            if self._drawn[i] is not None:
                info = self._add_info(info, {"randomized": self._drawn[i]}, int(i))
        return info

    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:  # fmt: skip
        """Reset every env, or with ``options={"reset_mask": mask}`` (a bool array, one per
        env, at least one True) only the envs of ``mask``: the others keep their episodes and
        observations, and the info holds the reset envs' rows alone (``_key`` masks), as
        `SyncVectorEnv` gives it. Seeds as `SyncVectorEnv` takes them."""
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, int):
            seeds = [seed + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed: got {len(seeds)} seeds, expected {self.num_envs}")
        options = dict(options or {})
        mask = self._reset_mask(options.pop("reset_mask", None))
        for i in np.flatnonzero(mask):
            self._restart(i, seed=seeds[i], options=options or None)
        info = batched(self.beds.infos())
        info = info if mask.all() else _rows_only(info, mask)
        return self.beds.observations(), self._with_drawn(info, mask)

    def _reset_mask(self, mask: Any) -> np.ndarray:
        """``options["reset_mask"]`` checked (all envs when it is absent)."""
        if mask is None:
            return np.ones(self.num_envs, bool)
        if (not isinstance(mask, np.ndarray) or mask.dtype != np.bool_
                or mask.shape != (self.num_envs,) or not mask.any()):  # fmt: skip
            raise ValueError(
                f"options['reset_mask']: got {mask!r}, expected a numpy bool array of shape "
                f"({self.num_envs},) with at least one True"
            )
        return mask.copy()

    # ------------------------------------------------------------------ stepping

    def lifts(self, actions: Any) -> tuple[np.ndarray, np.ndarray]:
        """Lift per column for each env's action, and whether it was clipped."""
        return self.beds.lifts_of(actions)

    def advance(self, actions: Any, mask: np.ndarray | None = None) -> tuple:
        """Step the envs in ``mask`` (all by default) with no autoreset; returns obs, rewards,
        terminated, truncated (False for the envs not stepped) and the info of every env as
        one array per key (the envs not stepped keep meaningless values)."""
        mask = np.ones(self.num_envs, bool) if mask is None else np.asarray(mask, bool)
        terms, ended = self.beds.step(actions, mask)
        self._elapsed += mask
        limit = self.max_episode_steps
        truncated = (self._elapsed >= limit) if limit is not None else np.zeros_like(mask)
        rewards = total_reward(terms)
        return (self.beds.observations(), rewards, ended & mask, truncated & mask,
                self.beds.infos(terms))  # fmt: skip

    def step(self, actions: Any) -> tuple:
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            return self._step_next(actions)
        if self.autoreset_mode == AutoresetMode.DISABLED and self._autoreset.any():
            raise ValueError(
                f"step: envs {np.flatnonzero(self._autoreset).tolist()} have ended their "
                "episodes; under AutoresetMode.DISABLED reset them first with "
                "reset(options={'reset_mask': mask})"
            )
        obs, rewards, terminated, truncated, info = self.advance(actions)
        ended = terminated | truncated
        if self.autoreset_mode == AutoresetMode.DISABLED or not ended.any():
            self._autoreset = ended
            return obs, rewards.astype(np.float64), terminated, truncated, batched(info)
        # SAME_STEP: the ended envs' last observation and info, then their reset
        final_obs = np.full(self.num_envs, None, object)
        for i in np.flatnonzero(ended):
            final_obs[i] = obs[i].copy()
        final_info = _rows_only(batched(info), ended)
        for i in np.flatnonzero(ended):
            self._restart(i)
        obs = self.beds.observations()
        info = batched(_merge_rows(info, self.beds.infos(), ended))  # a reset's info there
        info.update(final_obs=final_obs, _final_obs=ended.copy(), final_info=final_info,
                    _final_info=ended.copy())  # fmt: skip
        info = self._with_drawn(info, ended)
        self._autoreset[:] = False
        return obs, rewards.astype(np.float64), terminated, truncated, info

    def _step_next(self, actions: Any) -> tuple:
        """A step under NEXT_STEP: the envs that ended at the last step reset instead."""
        reset_now = self._autoreset.copy()
        obs, rewards, terminated, truncated, info = self.advance(actions, ~reset_now)
        if reset_now.any():
            rewards = np.where(reset_now, 0.0, rewards)
            for i in np.flatnonzero(reset_now):
                self._restart(i)
            obs = self.beds.observations()
            info = _merge_rows(info, self.beds.infos(), reset_now)  # a reset's info there
        self._autoreset = terminated | truncated
        info = batched(info)
        if reset_now.any():
            info = self._with_drawn(info, reset_now)
        return obs, rewards.astype(np.float64), terminated, truncated, info

    def render(self) -> tuple | None:
        if self.render_mode is None:
            return None
        snaps = [self.beds.snapshot(i) for i in range(self.num_envs)]
        if self.render_mode == "ansi":
            return tuple(render.text(s) for s in snaps)
        return tuple(render.frame(s) for s in snaps)

    # ------------------------------------------------------------------ state

    def set_rules(self, i: int, dynamics: dict[str, Any] | None = None,
                  profile: dict[str, Any] | None = None) -> None:  # fmt: skip
        """Give env ``i`` rule parameters of its own from its next step on, kept across resets:
        ``dynamics`` and ``profile`` are fields over the env's scenario (as the env's keyword
        arguments take them; ``None``: the scenario's own). Only the rules change: a reset's
        start bed is still poured under the scenario's rules, and the observation and action
        spaces stay. ``get_state`` carries them, so a fork or ``set_state`` takes them along.
        An env with ``randomize`` sets its rules afresh at every reset (the scenario's, with
        the draws), and a switch of scenario takes the new scenario's.
        """
        self.beds.set_overrides(i, dynamics, profile)

    def get_state(self, i: int) -> dict[str, Any]:
        """Env ``i``'s saved state, the form of the single env's ``get_state()`` (before its
        first reset: the unmeasured template bed and a fresh ``np_random``)."""
        rng = self._np_randoms[i]
        pending = self._pending[i]
        if isinstance(pending, dict):
            rng_state = pending
        elif pending is not None:
            rng_state = np.random.default_rng(int(pending)).bit_generator.state
        elif rng is not None:
            rng_state = rng.bit_generator.state
        else:
            rng_state = seeding.np_random(None)[0].bit_generator.state
        return env_state(self.beds, i, rng_state, generator_state(self._rules_rngs[i]))

    def set_state(self, i: int, state: dict[str, Any]) -> None:
        """Restore env ``i`` from a saved state (of either env)."""
        self.fork(state, [i])

    def fork(self, state: dict[str, Any], indices: Any, keep_stream: bool = True,
             stream_key: int | None = None) -> np.ndarray:  # fmt: skip
        """Copy one saved state (``get_state`` of either env) into the envs ``indices`` at
        once (the arrays are assigned with numpy broadcasting: no loop over lattices) and
        return their observations.

        ``keep_stream=True``: every copy keeps the source's random stream and ``np_random``
        (exact clones: the same actions give the same futures, for oracles).
        ``keep_stream=False``: copy ``k`` gets the stream
        :func:`seg_env.engine.rng.fork_streams` derives from the source's stream state and the
        lattice index ``indices[k]``, and an ``np_random`` (and, with ``randomize``, a draws'
        generator) seeded with that stream state, so that runs stay reproducible; with
        ``stream_key`` every copy gets the one stream derived from the source's stream state
        and that key instead (common random numbers for candidates compared against each
        other, whatever lattices they sit in). The forked envs' episode step counts start at 0.
        """
        check_env_state(state, self.scenario)
        rows = np.asarray(indices, np.int64).reshape(-1)
        if rows.size == 0:
            return self.beds.observations()[rows]
        if rows.min() < 0 or rows.max() >= self.num_envs or np.unique(rows).size != rows.size:
            raise ValueError(
                f"indices: got {rows.tolist()}, expected distinct envs in [0, {self.num_envs})"
            )
        if keep_stream:
            stream = None
            self._pending[rows] = [copy.deepcopy(state["np_random"])] * rows.size
        else:
            keys = rows if stream_key is None else np.full(rows.size, stream_key, np.int64)
            stream = fork_streams(int(state["engine"]["rng"][0]), keys)
            self._pending[rows] = stream.astype(object)
        self.beds.load(rows, state["engine"], stream, potential=float(state["potential"]))
        load_rules(self.beds, rows, state)
        if self.randomize is not None:  # the draws: the source's, or one per new stream
            for k, i in enumerate(rows):
                if not keep_stream:  # as a reset seeded with the copy's stream state
                    self._rules_rngs[i] = next_generator(None, int(stream[k]))
                elif "rules_rng" in state:  # (a state saved before it was kept: as it was)
                    self._rules_rngs[i] = generator_from(state["rules_rng"])
        self._elapsed[rows] = 0
        self._autoreset[rows] = False
        return self.beds.observations()[rows]


def _merge_rows(info: dict, other: dict, rows: np.ndarray) -> dict:
    """``info`` with ``other``'s values at the rows ``rows`` (nested dicts too)."""
    out = {}
    for key, value in info.items():
        if isinstance(value, dict):
            out[key] = _merge_rows(value, other[key], rows)
        else:
            out[key] = np.where(rows, other[key], value).astype(value.dtype)
    return out


def _rows_only(info: dict[str, Any], rows: np.ndarray) -> dict[str, Any]:
    """A batched info kept at ``rows`` alone: zeros elsewhere and ``_key`` masks of ``rows``,
    what `VectorEnv._add_info` makes of the infos of those envs only."""
    out: dict[str, Any] = {}
    for key, value in info.items():
        if key.startswith("_"):
            out[key] = rows.copy()
        elif isinstance(value, dict):
            out[key] = _rows_only(value, rows)
        else:
            out[key] = np.where(rows, value, np.zeros_like(value)).astype(value.dtype)
    return out


def batched(info: dict[str, Any]) -> dict[str, Any]:
    """What ``VectorEnv._add_info`` makes of one info per env when every env has every key:
    the array of each key and an all-True ``_key`` mask."""
    out: dict[str, Any] = {}
    for key, value in info.items():
        out[key] = batched(value) if isinstance(value, dict) else value
        n = len(next(iter(value.values()))) if isinstance(value, dict) else len(value)
        out[f"_{key}"] = np.ones(n, np.bool_)
    return out
