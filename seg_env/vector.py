"""A native batched VectorEnv (all lattices stepped in one parallel numba call) and an SB3
VecEnv adapter over it.

`gymnasium.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")` builds
:class:`VibratoryBedVectorEnv`. It keeps N single envs (:class:`~seg_env.env.VibratoryBedEnv`)
for their resets and seeding, but their lattices live in stacked arrays (each env's state is a
view of one row), so a step lifts and drops all N beds in one `prange` call and measures them
in another; observations and rewards are computed for the batch at once. With the same seeds
it gives bit for bit what `SyncVectorEnv` of the same envs gives, including episode ends.

Autoreset follows Gymnasium 1.x's default (`AutoresetMode.NEXT_STEP`): the step after an
episode ends resets that env and returns its first observation, with reward 0 and
`terminated = truncated = False`. Episodes are truncated after `max_episode_steps` (200) as
the registered `TimeLimit` does.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from stable_baselines3.common.vec_env.base_vec_env import VecEnv as VecEnvBase

from seg_env.codes import SMALL, SPECIES_VOID, WALL
from seg_env.engine.args import SCRATCH_FIELDS as WORK_FIELDS
from seg_env.engine.args import kernel_args
from seg_env.engine.batch import measure_batch, tap_batch
from seg_env.engine.measures import BedMeasures, measure_bed
from seg_env.engine.state import STATE_FIELDS
from seg_env.env import VibratoryBedEnv


class VibratoryBedVectorEnv(VectorEnv):
    """N copies of :class:`~seg_env.env.VibratoryBedEnv` stepped in one numba call."""

    metadata = {
        "autoreset_mode": AutoresetMode.NEXT_STEP,
        "render_modes": ["rgb_array", "ansi"],
        "render_fps": 10,
    }

    def __init__(self, num_envs: int = 1, max_episode_steps: int | None = 200,
                 **env_kwargs: Any) -> None:  # fmt: skip
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs: got {num_envs!r}, expected a positive integer")
        if env_kwargs.get("render_mode") == "human":
            raise ValueError("render_mode: got 'human', expected 'rgb_array', 'ansi' or None")
        self.envs = [VibratoryBedEnv(**env_kwargs) for _ in range(num_envs)]
        first = self.envs[0]
        self.num_envs = num_envs
        self.max_episode_steps = max_episode_steps
        self.render_mode = first.render_mode
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(first.observation_space, num_envs)
        self.action_space = batch_space(first.action_space, num_envs)
        self._state = {k: np.stack([getattr(e.simulation.state, k) for e in self.envs])
                       for k in STATE_FIELDS}  # fmt: skip
        self._work = {k: np.stack([getattr(e.simulation._work, k) for e in self.envs])
                      for k in WORK_FIELDS}  # fmt: skip
        for i in range(num_envs):
            self._link(i)
        meter = first._meter
        width = first.scenario.container.width
        self._m = BedMeasures(
            surface=np.zeros((num_envs, width), np.int64),
            top_owner=np.zeros((num_envs, width), np.int64),
            column_cells=np.zeros((num_envs, width), np.int64),
            band_total=np.zeros((num_envs,) + meter.out.band_total.shape, np.int64),
            band_intruder=np.zeros((num_envs,) + meter.out.band_intruder.shape, np.int64),
            bin_total=np.zeros((num_envs,) + meter.out.bin_total.shape, np.int64),
            bin_intruder=np.zeros((num_envs,) + meter.out.bin_intruder.shape, np.int64),
            bin_particles=np.zeros((num_envs,) + meter.out.bin_particles.shape, np.int64),
        )
        self._n_bins = np.zeros(num_envs, np.int64)
        self._lacey = np.zeros(num_envs)
        self._progress = np.zeros(num_envs)
        self._elapsed = np.zeros(num_envs, np.int64)
        self._autoreset = np.zeros(num_envs, bool)
        self._stats = np.zeros((num_envs, 5), np.int64)
        self._observations = np.zeros(self.observation_space.shape, self.observation_space.dtype)

    # ------------------------------------------------------------------ linking

    def _link(self, i: int) -> None:
        """Make env ``i``'s lattice a view of row ``i`` of the stacked arrays."""
        state = self.envs[i].simulation.state
        work = self.envs[i].simulation._work
        for key in STATE_FIELDS:
            rows = self._state[key]
            mine = getattr(state, key)
            if mine.shape != rows.shape[1:]:
                raise ValueError(
                    f"{key}: env {i} has shape {mine.shape}, expected {rows.shape[1:]} "
                    "(all envs of a vector env share one scenario)"
                )
            if not np.shares_memory(mine, rows):
                rows[i] = mine
                setattr(state, key, rows[i])
        for key in WORK_FIELDS:
            rows = self._work[key]
            if not np.shares_memory(getattr(work, key), rows):
                rows[i] = getattr(work, key)
                setattr(work, key, rows[i])

    # ------------------------------------------------------------------ resets

    def reset_one(self, i: int, seed: int | None = None,
                  options: dict | None = None) -> tuple[np.ndarray, dict]:  # fmt: skip
        """Reset env ``i`` alone (as its own ``reset`` would); returns its obs and info."""
        if options and "scenario" in options:
            raise ValueError("options['scenario']: not supported by the vector env")
        obs, info = self.envs[i].reset(seed=seed, options=options)
        self._link(i)
        self._measure_row(i)
        self._progress[i] = self.envs[i]._progress
        self._elapsed[i] = 0
        self._autoreset[i] = False
        return obs, info

    def __setstate__(self, state: dict) -> None:
        """After unpickling or deep-copying, point every env back at its row of the stacks."""
        self.__dict__.update(state)
        for i, env in enumerate(self.envs):
            for key in STATE_FIELDS:
                setattr(env.simulation.state, key, self._state[key][i])
            for key in WORK_FIELDS:
                setattr(env.simulation._work, key, self._work[key][i])

    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:  # fmt: skip
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, int):
            seeds = [seed + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed: got {len(seeds)} seeds, expected {self.num_envs}")
        infos: dict[str, Any] = {}
        for i, s in enumerate(seeds):
            obs, info = self.reset_one(i, seed=s, options=options)
            self._observations[i] = obs
            infos = self._add_info(infos, info, i)
        return self._observations.copy(), infos

    # ------------------------------------------------------------------ stepping

    def lifts(self, actions: Any) -> tuple[np.ndarray, np.ndarray]:
        """Lift per column for each env's action (the single env's pipeline, batched)."""
        first = self.envs[0]
        arr = np.asarray(actions)
        if arr.shape != (self.num_envs, first.n_zones):
            raise ValueError(
                f"actions: got shape {arr.shape}, expected ({self.num_envs}, {first.n_zones})"
            )
        if arr.dtype.kind not in "iuf" or arr.dtype == np.bool_:
            raise ValueError(f"actions: got dtype {arr.dtype}, expected numbers")
        arr = arr.astype(np.float64)
        if not np.all(np.isfinite(arr)):
            raise ValueError("actions: got non-finite values, expected finite ones")
        return first.lift_rows(arr)

    def advance(self, actions: Any, mask: np.ndarray) -> tuple:
        """Step the envs in ``mask``; returns obs, rewards, terminated, truncated and a list of
        per-env info dicts (``None`` for the envs not stepped)."""
        first = self.envs[0]
        lift, clipped = self.lifts(actions)
        cells = self._m.column_cells
        mean_lift = (cells * lift).sum(axis=1) / np.maximum(cells.sum(axis=1), 1)
        tables = first.simulation._work.tables
        args = kernel_args(self._state, self._work, tables, first.scenario.dynamics)
        tap_batch(lift, mask, self._stats, *args)
        self._measure_all()
        energy = -first.energy_cost * mean_lift / first.max_lift
        seg = self._segregation()
        at_top = self._at_top()
        if first.task == "mixing":
            terms = {"segregation": -np.abs(seg), "energy": energy}
            terminated = np.zeros(self.num_envs, bool)
        else:
            progress = self._intruder_progress()
            terms = {"progress": progress - self._progress, "energy": energy}
            self._progress = np.where(mask, progress, self._progress)
            for i in np.flatnonzero(mask):  # the envs' own reward memory, for get_state
                self.envs[i]._progress = float(self._progress[i])
            terminated = at_top.all(axis=1)
        rewards = sum(terms.values())
        self._elapsed += mask
        limit = self.max_episode_steps
        truncated = (self._elapsed >= limit) if limit is not None else np.zeros_like(mask)
        obs = self._observe(seg)
        infos = []
        for i in range(self.num_envs):
            if not mask[i]:
                infos.append(None)
                continue
            infos.append({
                "cycle": int(self._state["counters"][i, 0]),
                "segregation_index": float(seg[i]),
                "lacey_index": float(self._lacey[i]),
                "intruders_at_surface": int(at_top[i].sum()),
                "n_intruders": int(first._intruders.size),
                "mean_lift": float(mean_lift[i]),
                "action_clipped": bool(clipped[i]),
                "rewards": {k: float(v[i]) for k, v in terms.items()},
            })  # fmt: skip
        return obs, rewards, terminated & mask, truncated & mask, infos

    def step(self, actions: Any) -> tuple:
        reset_now = self._autoreset.copy()
        obs, rewards, terminated, truncated, step_infos = self.advance(actions, ~reset_now)
        rewards = np.where(reset_now, 0.0, rewards)
        if not reset_now.any():
            infos = batched_infos(step_infos)
        else:
            infos = {}
        for i in range(self.num_envs if reset_now.any() else 0):
            if reset_now[i]:
                obs_i, info_i = self.reset_one(i)
                obs[i] = obs_i
            else:
                info_i = step_infos[i]
            infos = self._add_info(infos, info_i, i)
        self._observations = obs
        self._autoreset = terminated | truncated
        return (obs.copy(), rewards.astype(np.float64), terminated.copy(), truncated.copy(),
                infos)  # fmt: skip

    def render(self) -> tuple | None:
        if self.render_mode is None:
            return None
        return tuple(env.render() for env in self.envs)

    def close_extras(self, **kwargs: Any) -> None:
        for env in self.envs:
            env.close()

    # ------------------------------------------------------------------ measures

    def _measure_all(self) -> None:
        first = self.envs[0]
        meter = first._meter
        m = self._m
        measure_batch(self._state["owner"], self._state["centre"], meter.species,
                      meter.zone_of_column, meter.n_zones, meter.n_bands, meter.bin_size,
                      m.surface, m.top_owner, m.band_total, m.band_intruder, m.bin_total,
                      m.bin_intruder, m.bin_particles, m.column_cells, self._n_bins,
                      self._lacey)  # fmt: skip

    def _measure_row(self, i: int) -> None:
        meter = self.envs[0]._meter
        m = self._m
        self._n_bins[i], self._lacey[i] = measure_bed(
            self._state["owner"][i], self._state["centre"][i], meter.species,
            meter.zone_of_column, meter.n_zones, meter.n_bands, meter.bin_size, m.surface[i],
            m.top_owner[i], m.band_total[i], m.band_intruder[i], m.bin_total[i],
            m.bin_intruder[i], m.bin_particles[i], m.column_cells[i],
        )  # fmt: skip

    def _heights(self) -> np.ndarray:
        return self._state["centre"][:, :, 0].astype(np.float64) - 1.0

    def _segregation(self) -> np.ndarray:
        meter = self.envs[0]._meter
        if meter.intruders.size == 0 or not meter.small.any():
            return np.full(self.num_envs, np.nan)
        z = self._heights()
        bed = np.maximum(self._m.surface.mean(axis=1), 1.0)
        return (z[:, ~meter.small].mean(axis=1) - z[:, meter.small].mean(axis=1)) / bed

    def _at_top(self) -> np.ndarray:
        meter = self.envs[0]._meter
        n = meter.species.shape[0]
        shown = np.zeros((self.num_envs, n + 1), bool)
        np.put_along_axis(shown, np.where(self._m.top_owner < 0, n, self._m.top_owner), True,
                          axis=1)  # fmt: skip
        return shown[:, meter.intruders]

    def _intruder_progress(self) -> np.ndarray:
        intruders = self.envs[0]._intruders
        if intruders.size == 0:
            return np.zeros(self.num_envs)
        z = self._heights()[:, intruders]
        return z.mean(axis=1) / np.maximum(self._m.surface.mean(axis=1), 1.0)

    def _observe(self, seg: np.ndarray) -> np.ndarray:
        first = self.envs[0]
        m = self._m
        species_of = first._species
        if first.obs_mode == "image":
            owner = self._state["owner"][:, ::-1]
            species = np.where(owner >= 0, species_of[np.maximum(owner, 0)], SPECIES_VOID)
            image = np.stack([species == SMALL, species > SMALL, owner == WALL], axis=1)
            return np.ascontiguousarray(image.astype(np.uint8) * 255)
        if first.obs_mode == "surface":
            top = np.where(m.top_owner >= 0, species_of[np.maximum(m.top_owner, 0)], SPECIES_VOID)
            return np.concatenate([m.surface / first._rows, top], axis=1).astype(np.float32)
        zone_of = first._zone_of_column
        per_zone = np.bincount(zone_of, minlength=first.n_zones)
        zones = np.stack([np.bincount(zone_of, weights=row, minlength=first.n_zones)
                          for row in m.surface])  # fmt: skip
        zones = zones / per_zone / first._rows
        bands = m.band_intruder / np.maximum(m.band_total, 1)
        if first._intruders.size:
            mean_z = self._heights()[:, first._intruders].mean(axis=1) / first._rows
        else:
            mean_z = np.zeros(self.num_envs)
        seg = np.where(np.isfinite(seg), np.clip(seg, -1.0, 1.0), 0.0)
        cycle = np.minimum(self._state["counters"][:, 0] / first.horizon, 1.0)
        out = np.concatenate([zones, bands, mean_z[:, None], seg[:, None], cycle[:, None]],
                             axis=1)  # fmt: skip
        space = first.observation_space
        return np.clip(out, space.low, space.high).astype(np.float32)


def batched_infos(infos: list[dict[str, Any]]) -> dict[str, Any]:
    """What ``VectorEnv._add_info`` makes of one info dict per env when every env has every
    key: an array per key (dtype of the first env's value) and an all-True ``_key`` mask."""
    out: dict[str, Any] = {}
    everyone = np.ones(len(infos), np.bool_)
    for key, value in infos[0].items():
        if isinstance(value, dict):
            out[key] = batched_infos([info[key] for info in infos])
        else:
            out[key] = np.array([info[key] for info in infos], dtype=type(value))
        out[f"_{key}"] = everyone.copy()
    return out


class SB3VecEnv(VecEnvBase):
    """Stable-Baselines3 ``VecEnv`` over :class:`VibratoryBedVectorEnv`.

    SB3 resets an env in the step that ends its episode: the returned observation is the new
    episode's first, the last one is ``infos[i]["terminal_observation"]``, and
    ``infos[i]["TimeLimit.truncated"]`` (on every step) tells a time limit from a real end, as
    SB3's ``DummyVecEnv`` does. Rewards are float32, ``dones = terminated | truncated``.
    """

    def __init__(self, venv: VibratoryBedVectorEnv) -> None:
        self.venv = venv
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        obs = np.zeros(self.venv.observation_space.shape, self.venv.observation_space.dtype)
        for i in range(self.num_envs):
            obs[i], self.reset_infos[i] = self.venv.reset_one(
                i, seed=self._seeds[i], options=self._options[i] or None
            )
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> tuple:
        everyone = np.ones(self.num_envs, bool)
        obs, rewards, terminated, truncated, infos = self.venv.advance(self._actions, everyone)
        dones = terminated | truncated
        for i, info in enumerate(infos):
            info["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            if dones[i]:
                info["terminal_observation"] = obs[i].copy()
                obs[i], self.reset_infos[i] = self.venv.reset_one(i)
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    def _targets(self, indices: Any) -> list:
        return [self.venv.envs[i] for i in self._get_indices(indices)]

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        return [getattr(env, attr_name) for env in self._targets(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        for env in self._targets(indices):
            setattr(env, attr_name, value)

    def env_method(self, method_name: str, *args: Any, indices: Any = None,
                   **kwargs: Any) -> list[Any]:  # fmt: skip
        return [getattr(env, method_name)(*args, **kwargs) for env in self._targets(indices)]

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> list[np.ndarray | None]:
        return [env.render() for env in self.venv.envs]
