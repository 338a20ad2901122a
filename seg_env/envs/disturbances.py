"""Disturbances as wrappers: noisy and late sensors, lagging and faulty actuators.

Each disturbance has a single-env form (a :class:`gymnasium.Wrapper`) and a vector form (a
:class:`gymnasium.vector.VectorWrapper`) that works on the native
:class:`seg_env.envs.vector.VibratoryBedVectorEnv` and on any ``VectorEnv`` with Box
observations (``SyncVectorEnv``, ``AsyncVectorEnv``, another wrapper). The vector form gives
bit for bit what ``SyncVectorEnv`` of the single form gives (``gym.make_vec(id,
vectorization_mode="sync", wrappers=[lambda e: Single(e, ...)])``), under each autoreset mode
(``NEXT_STEP``, ``SAME_STEP``, ``DISABLED``: read from ``env.metadata["autoreset_mode"]``) and
through ``reset(options={"reset_mask": mask})`` (tested):

- Gaussian observation noise: :class:`ObservationNoise`, :class:`VectorObservationNoise`;
- observation delay of k steps: :class:`ObservationDelay` (``start="zeros"`` is
  ``gymnasium.wrappers.DelayObservation``), :class:`VectorObservationDelay`;
- action lag of k steps: :class:`ActionLag`, :class:`VectorActionLag`;
- a stuck zone: :class:`StuckZone`, :class:`VectorStuckZone`;
- a gain error on the commanded lift: :class:`LiftGain`, :class:`VectorLiftGain`;
- dropped columns of the ``surface`` observation: :class:`DropColumns`,
  :class:`VectorDropColumns`.

Randomness. The wrappers that draw (the noise; the dropped columns when they are drawn) own a
generator each, never the env's ``np_random`` (so the start beds do not change):
``reset(seed=s)`` makes it ``np.random.default_rng([s, KEY])`` (a
:class:`numpy.random.SeedSequence` of the seed and a fixed key per wrapper kind,
:data:`NOISE_KEY`, :data:`DROP_KEY`); ``reset(seed=None)`` continues it (a fresh one from the
OS's entropy before the first seeded reset), as an env's ``np_random`` does. In the vector form
env ``i`` owns its own generator, seeded as ``SyncVectorEnv`` seeds its envs (``seed + i`` for
an int, ``seed[i]`` for a list), and an autoreset continues it.

Episodes. A wrapper's buffers (the delay's observations, the lag's actions, the dropped
columns of an episode) restart whenever its env resets: at ``reset``, at a masked reset of
that env, and at an autoreset (``NEXT_STEP``: the step after the end, whose action the env
ignores and the wrapper does not record; ``SAME_STEP``: the ending step, after the wrapper has
made that step's observation, which it puts in ``info["final_obs"]``).

Nothing else changes: the wrappers never touch the engine state (no particle is made or lost);
rewards, ``terminated``, ``truncated`` and ``info`` pass through unchanged (``final_obs``
excepted: it holds the wrapped observation). Bad parameters are a ``ValueError`` that names
the field, the value and what is expected.
"""

from __future__ import annotations

import copy
from collections import deque
from collections.abc import Callable
from typing import Any, ClassVar, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv, VectorWrapper
from gymnasium.vector.utils import batch_space
from gymnasium.wrappers import DelayObservation, TransformAction
from gymnasium.wrappers import vector as vector_wrappers
from gymnasium.wrappers.utils import create_zero_array

__all__ = [
    "DROP_KEY",
    "NOISE_KEY",
    "ActionLag",
    "DropColumns",
    "LiftGain",
    "ObservationDelay",
    "ObservationNoise",
    "StuckZone",
    "VectorActionLag",
    "VectorDropColumns",
    "VectorLiftGain",
    "VectorObservationDelay",
    "VectorObservationNoise",
    "VectorStuckZone",
]

#: the key of the noise wrappers' generators: ``default_rng([seed, NOISE_KEY])``
NOISE_KEY = 0x4E4F495345
#: the key of the dropped-columns wrappers' generators: ``default_rng([seed, DROP_KEY])``
DROP_KEY = 0x44524F50

DELAY_STARTS = ("reset", "zeros")
DROP_RESAMPLES = ("episode", "step")


# ---------------------------------------------------------------------- checks


def _is_int(value: Any) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(
        value, (bool, np.bool_)
    )


def _count(name: str, value: Any) -> int:
    """``value`` as an int >= 0, or a ValueError naming ``name``."""
    if not _is_int(value) or value < 0:
        raise ValueError(f"{name}: got {value!r}, expected an integer >= 0")
    return int(value)


def _flag(name: str, value: Any) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name}: got {value!r}, expected True or False")
    return bool(value)


def _choice(name: str, value: Any, options: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in options:
        raise ValueError(f"{name}: got {value!r}, expected one of {options}")
    return value


def _float_box(name: str, space: Any) -> spaces.Box:
    """``space`` if it is a Box of floats, else a ValueError."""
    if not isinstance(space, spaces.Box) or not np.issubdtype(space.dtype, np.floating):
        raise ValueError(
            f"{name}: got {space!r}, expected a Box of floats (obs='features' or 'surface'; "
            "the uint8 image is refused)"
        )
    return space


def _box(name: str, space: Any) -> spaces.Box:
    if not isinstance(space, spaces.Box):
        raise ValueError(f"{name}: got {space!r}, expected a Box")
    return space


def _std(value: Any, shape: tuple[int, ...]) -> float | np.ndarray:
    """The noise's ``std``: a finite number >= 0, or an array of them of the observation's
    shape (one per component)."""
    expected = f"a finite number >= 0, or an array of them of shape {shape}"
    if _is_number(value):
        if not np.isfinite(value) or value < 0:
            raise ValueError(f"std: got {value!r}, expected {expected}")
        return float(value)
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"std: got {value!r}, expected {expected}") from None
    if arr.shape != shape or not np.isfinite(arr).all() or (arr < 0).any():
        raise ValueError(f"std: got {value!r}, expected {expected}")
    return arr


def _zone(value: Any, n_zones: int) -> int:
    if not _is_int(value) or not 0 <= value < n_zones:
        raise ValueError(f"zone: got {value!r}, expected an integer in [0, {n_zones - 1}]")
    return int(value)


def _action_kind(space: Any) -> tuple[np.ndarray, np.ndarray, bool]:
    """The lowest and highest value of each component of an action space (float64) and
    whether it is discrete: a Box or a MultiDiscrete of one dimension."""
    if isinstance(space, spaces.Box) and len(space.shape) == 1:
        return space.low.astype(np.float64), space.high.astype(np.float64), False
    if isinstance(space, spaces.MultiDiscrete) and space.nvec.ndim == 1:
        low = space.start.astype(np.float64)
        return low, low + space.nvec.astype(np.float64) - 1.0, True
    raise ValueError(
        f"action_space: got {space!r}, expected a 1-D Box (action='continuous') or "
        "MultiDiscrete (action='discrete')"
    )


def _action_value(name: str, value: Any, space: Any, zone: int | None = None) -> np.ndarray:
    """An action (``zone=None``) or one component of it (``zone``), checked against
    ``space`` (inside it; integers for a MultiDiscrete), as float64."""
    low, high, discrete = _action_kind(space)
    if zone is not None:
        low, high = low[zone : zone + 1], high[zone : zone + 1]
    shape = () if zone is not None else low.shape
    if zone is not None:
        what = "an integer" if discrete else "a number"
        expected = f"{what} in [{low[0]:g}, {high[0]:g}] (zone {zone} of {space})"
    else:
        expected = f"an action of shape {shape} inside {space}"
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: got {value!r}, expected {expected}") from None
    if isinstance(value, (bool, np.bool_, str)) or arr.shape != shape:
        raise ValueError(f"{name}: got {value!r}, expected {expected}")
    flat = arr.reshape(-1)
    bad = ~np.isfinite(flat) | (flat < low) | (flat > high)
    if discrete:
        bad |= flat != np.floor(flat)
    if bad.any():
        raise ValueError(f"{name}: got {value!r}, expected {expected}")
    return arr


def _gain(value: Any, n_zones: int) -> float | np.ndarray:
    expected = f"a finite number > 0, or a sequence of {n_zones} of them (one per zone)"
    if _is_number(value):
        if not np.isfinite(value) or value <= 0:
            raise ValueError(f"gain: got {value!r}, expected {expected}")
        return float(value)
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"gain: got {value!r}, expected {expected}") from None
    if arr.shape != (n_zones,) or not np.isfinite(arr).all() or (arr <= 0).any():
        raise ValueError(f"gain: got {value!r}, expected {expected}")
    return arr


def _checked_actions(actions: Any, shape: tuple[int, ...], name: str) -> np.ndarray:
    """``actions`` as a float64 copy of ``shape`` (finite numbers), else a ValueError."""
    arr = np.asarray(actions)
    if arr.shape != shape:
        raise ValueError(f"{name}: got shape {arr.shape}, expected {shape}")
    if arr.dtype.kind not in "iuf":
        raise ValueError(f"{name}: got dtype {arr.dtype}, expected numbers")
    arr = arr.astype(np.float64)
    if not np.isfinite(arr).all():
        raise ValueError(f"{name}: got {arr.tolist()}, expected finite values")
    return arr


def _next_rng(rng: np.random.Generator | None, seed: Any, key: int) -> np.random.Generator:
    """A wrapper's generator after a reset with ``seed``: ``default_rng([seed, key])`` for a
    seed; the same generator (continued) for ``None``, a fresh one before the first."""
    if seed is None:
        return rng if rng is not None else np.random.default_rng()
    if not _is_int(seed) or seed < 0:
        raise ValueError(f"seed: got {seed!r}, expected an integer >= 0 or None")
    return np.random.default_rng([int(seed), key])


def _env_seeds(seed: Any, n: int) -> list[Any]:
    """Each env's seed of a vector reset, as ``SyncVectorEnv`` shares them out."""
    if seed is None:
        return [None] * n
    if _is_int(seed):
        return [int(seed) + i for i in range(n)]
    seeds = list(seed)
    if len(seeds) != n:
        raise ValueError(f"seed: got {len(seeds)} seeds, expected {n}")
    return seeds


def _obs_mode(env: Any) -> str | None:
    """The ``obs`` mode of a seg_env env or vector env (``None`` if it cannot tell)."""
    base = env.unwrapped
    mode = getattr(base, "obs_mode", None)
    if mode is None and hasattr(base, "get_attr"):
        try:
            mode = base.get_attr("obs_mode")[0]
        except Exception:  # not a seg_env env inside
            mode = None
    return mode


def _surface_width(env: Any, space: Any) -> int:
    """The number of columns of a surface observation; a ValueError for another one."""
    mode = _obs_mode(env)
    if mode != "surface":
        raise ValueError(
            f"obs: got {mode!r}, expected 'surface' (the dropped columns are columns of the "
            "surface observation: make the env with obs='surface')"
        )
    box = _float_box("observation_space", space)
    if len(box.shape) != 1 or box.shape[0] % 2:
        raise ValueError(f"observation_space: got {box!r}, expected a surface Box of (2 W,)")
    return box.shape[0] // 2


# ---------------------------------------------------------------------- pure transforms


def _add_noise(obs: np.ndarray, z: np.ndarray, std: float | np.ndarray, low: np.ndarray,
               high: np.ndarray, clip: bool, dtype: np.dtype) -> np.ndarray:  # fmt: skip
    """``obs + std * z`` in float64, cast to ``dtype``, clipped to ``[low, high]`` if ``clip``
    (element by element, so a batch gives each row what the row alone gives)."""
    noisy = (np.asarray(obs, np.float64) + std * z).astype(dtype)
    if clip:
        np.clip(noisy, low, high, out=noisy)
    return noisy


def _stick(actions: Any, zone: int, value: float) -> np.ndarray:
    """The actions (float64, any leading axes) with component ``zone`` set to ``value``."""
    out = np.array(actions, dtype=np.float64)
    out[..., zone] = value
    return out


def _scale(actions: Any, low: np.ndarray, gain: float | np.ndarray,
           discrete: bool) -> np.ndarray:  # fmt: skip
    """``low + gain * (a - low)`` in float64: the commanded lift ``a - low`` times ``gain``;
    for a discrete action the scaled rows are rounded to the nearest whole row, halves up
    (``floor(x + 0.5)``, as the env rounds its lifts)."""
    scaled = gain * (np.asarray(actions, np.float64) - low)
    if discrete:
        scaled = np.floor(scaled + 0.5)
    return low + scaled


def _drop(obs: np.ndarray, mask: np.ndarray, width: int, fill: float) -> np.ndarray:
    """A copy of surface observations ``obs`` (``(..., 2 W)``) with the height and the top
    species of each column of ``mask`` (``(..., W)`` bool) set to ``fill``."""
    out = np.array(obs, copy=True)
    out[..., :width][mask] = fill
    out[..., width:][mask] = fill
    return out


def _drop_space(space: spaces.Box, droppable: np.ndarray, fill: float) -> spaces.Box:
    """``space`` widened to hold ``fill`` at the columns ``droppable`` (``(W,)`` bool)."""
    at = np.concatenate([droppable, droppable])
    low = np.where(at, np.minimum(space.low, fill), space.low).astype(space.dtype)
    high = np.where(at, np.maximum(space.high, fill), space.high).astype(space.dtype)
    return spaces.Box(low, high, space.shape, space.dtype)


def _noise_space(space: spaces.Box, std: float | np.ndarray, clip: bool) -> spaces.Box:
    """``space``, or unbounded at the noisy components when the noise is not clipped."""
    if clip:
        return space
    noisy = np.broadcast_to(np.asarray(std) > 0, space.shape)
    low = np.where(noisy, -np.inf, space.low).astype(space.dtype)
    high = np.where(noisy, np.inf, space.high).astype(space.dtype)
    return spaces.Box(low, high, space.shape, space.dtype)


# ---------------------------------------------------------------------- single env


class ObservationNoise(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """Gaussian sensor noise on every observation (the reset's included).

    The observation ``o`` becomes ``float32(o + std * z)`` (the sum in float64, ``z`` a
    standard normal draw per component from the wrapper's own generator; ``std`` a number, or
    an array of the observation's shape, e.g. ``np.r_[np.full(W, 0.01), np.zeros(W)]`` for
    the heights of a surface observation alone), then, with ``clip=True`` (the default),
    clipped to the observation space, which is kept; with ``clip=False`` the space is
    unbounded at the components with ``std > 0``. ``std = 0`` gives the env's observations
    bit for bit (the draws are still made). Needs a Box of floats (``obs="features"`` or
    ``"surface"``). Generator: ``default_rng([seed, NOISE_KEY])`` at ``reset(seed=seed)``,
    continued by ``reset(seed=None)``.
    """

    def __init__(self, env: gym.Env, std: float | np.ndarray, clip: bool = True) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, std=std, clip=clip)
        gym.ObservationWrapper.__init__(self, env)
        box = _float_box("observation_space", env.observation_space)
        self.std = _std(std, box.shape)
        self.clip = _flag("clip", clip)
        self._low, self._high = box.low, box.high
        self.observation_space = _noise_space(box, self.std, self.clip)
        self._rng: np.random.Generator | None = None

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:  # fmt: skip
        obs, info = self.env.reset(seed=seed, options=options)
        self._rng = _next_rng(self._rng, seed, NOISE_KEY)
        return self.observation(obs), info

    def observation(self, observation: np.ndarray) -> np.ndarray:
        """One noisy reading of ``observation`` (draws from the wrapper's generator)."""
        if self._rng is None:
            self._rng = np.random.default_rng()
        z = self._rng.standard_normal(self._low.shape)
        return _add_noise(observation, z, self.std, self._low, self._high, self.clip,
                          self.observation_space.dtype)  # fmt: skip


class ObservationDelay(DelayObservation):
    """The observation of ``delay`` steps ago: ``gymnasium.wrappers.DelayObservation`` with a
    choice of what the first ``delay`` steps of an episode show.

    Step ``t`` of an episode (the reset is ``t = 0``) returns ``o[t - delay]``, the env's
    observation ``delay`` steps back; before there is one (``t < delay``) it returns
    ``o[0]``, the reset's observation, with ``start="reset"`` (the default: a sensor that holds
    its first reading), or zeros (clipped into the observation space) with ``start="zeros"``,
    which is exactly ``gymnasium.wrappers.DelayObservation``. ``delay = 0`` is the env
    itself. Rewards, ends and infos are not delayed. The observation space is kept.
    """

    def __init__(self, env: gym.Env, delay: int, start: str = "reset") -> None:
        gym.utils.RecordConstructorArgs.__init__(self, delay=delay, start=start)
        delay = _count("delay", delay)
        self.start = _choice("start", start, DELAY_STARTS)
        DelayObservation.__init__(self, env, delay)

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[Any, dict]:  # fmt: skip
        obs, info = self.env.reset(seed=seed, options=options)
        self.observation_queue.clear()
        if self.start == "reset":
            self.observation_queue.extend(copy.deepcopy(obs) for _ in range(self.delay))
        return self.observation(obs), info


class ActionLag(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """The env applies the action of ``lag`` steps ago.

    Step ``t`` of an episode (the first step after a reset is ``t = 0``) applies ``a[t -
    lag]``, the action given ``lag`` steps earlier; the first ``lag`` steps (``t < lag``)
    apply ``initial``: ``"first"`` (the default) the episode's first action ``a[0]`` (so
    ``a[0]`` is applied ``lag + 1`` times), ``"low"`` the action space's lowest value (no
    commanded lift: -1 in every zone, or 0 for ``action="discrete"``; the env still raises
    the lift to its ``min_mean_lift``), or an action of the space. The actions are held as
    float64 (exact for float32 and integer actions) and checked when given (shape, numbers,
    finite); what the env applied last is :attr:`last_applied`. ``lag = 0`` is the env
    itself (the action passed on as float64). The queue restarts at every reset.
    """

    def __init__(self, env: gym.Env, lag: int, initial: str | Any = "first") -> None:
        gym.utils.RecordConstructorArgs.__init__(self, lag=lag, initial=initial)
        gym.Wrapper.__init__(self, env)
        self.lag = _count("lag", lag)
        self._initial = _lag_initial(initial, env.action_space)
        self.initial = initial
        self._shape = env.action_space.shape
        self._queue: deque[np.ndarray] = deque()
        self._first: np.ndarray | None = None
        self.last_applied: np.ndarray | None = None

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[Any, dict]:  # fmt: skip
        self._queue.clear()
        self._first = None
        return self.env.reset(seed=seed, options=options)

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict]:
        a = _checked_actions(action, self._shape, "action")
        if self.lag == 0:
            applied = a
        elif len(self._queue) == self.lag:
            applied = self._queue[0]
        elif self._initial is None:  # "first"
            applied = a if self._first is None else self._first
        else:
            applied = self._initial
        result = self.env.step(applied)
        self.last_applied = applied
        if self.lag:
            if self._first is None:
                self._first = a
            self._queue.append(a)
            if len(self._queue) > self.lag:
                self._queue.popleft()
        return result


def _lag_initial(initial: Any, space: Any) -> np.ndarray | None:
    """``None`` for ``"first"``, else the action the first steps apply (float64)."""
    if isinstance(initial, str):
        _choice("initial", initial, ("first", "low"))
        if initial == "first":
            return None
        return _action_kind(space)[0]
    return _action_value("initial", initial, space)


class StuckZone(TransformAction):
    """A stuck actuator: zone ``zone``'s component of every action is replaced by ``value``.

    ``value`` is in the action's units (``[-1, 1]`` continuous: commanded lift ``(value + 1)
    / 2 * max_lift`` rows at the zone's centre; an integer in ``[0, max_lift]`` rows for
    ``action="discrete"``); the other zones pass unchanged. The action passed on is a float64
    copy. The lift pipeline (interpolation, wall attenuation, the minimum mean lift, rounding)
    then runs as usual, so the stuck zone's value reaches the neighbouring columns through the
    interpolation, as a stuck actuator's would. Stateless (``gymnasium.wrappers.TransformAction``).
    """

    def __init__(self, env: gym.Env, zone: int, value: float) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, zone=zone, value=value)
        low, _, _ = _action_kind(env.action_space)
        self.zone = _zone(zone, low.shape[0])
        self.value = float(_action_value("value", value, env.action_space, self.zone))
        TransformAction.__init__(self, env, self._stick, None)

    def _stick(self, action: Any) -> np.ndarray:
        return _stick(action, self.zone, self.value)


class LiftGain(TransformAction):
    """A gain error on the lift: every zone's commanded lift is ``gain`` times the commanded
    one.

    In the env a zone's value ``a`` commands ``(a + 1) / 2 * max_lift`` rows (continuous) or
    ``a`` rows (discrete): a lift proportional to ``a - low``, with ``low`` the action
    space's lowest value (-1 or 0). The wrapper passes on ``a' = low + gain * (a - low)``
    (float64) for a continuous action, so the commanded lift is exactly ``gain`` times the
    agent's (up to float64's rounding), and ``a' = floor(gain * a + 0.5)`` for a discrete
    one (``gain * a`` rows to the nearest whole row, halves up: a discrete command is whole
    rows). The env's pipeline follows: the interpolation and wall attenuation (linear, so the
    gain goes through), the raise to ``min_mean_lift``, the clip to ``[0, max_lift]`` (with
    ``gain > 1`` a command beyond the top saturates and ``info["action_clipped"]`` is True)
    and the rounding to whole rows. ``gain`` is a number > 0 or one per zone. Stateless
    (``gymnasium.wrappers.TransformAction``).
    """

    def __init__(self, env: gym.Env, gain: float | Any) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, gain=gain)
        low, _, self._discrete = _action_kind(env.action_space)
        self.gain = _gain(gain, low.shape[0])
        self._low = low
        TransformAction.__init__(self, env, self._scale, None)

    def _scale(self, action: Any) -> np.ndarray:
        return _scale(action, self._low, self.gain, self._discrete)


class DropColumns(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """Dead columns of the camera: some columns of the ``surface`` observation read ``fill``.

    The surface observation is ``(2 W,)``: the height of each inner column, then the species
    at its top. For each dropped column ``c`` both entries, ``c`` and ``W + c``, are replaced
    by ``fill`` (default -1.0, a value no column reads; the observation space is widened to
    hold it). Which columns: ``columns``, a fixed set (every episode, every step), or ``n``,
    that many distinct columns drawn from the wrapper's generator
    (``Generator.choice(W, n, replace=False)``) once per episode at its reset
    (``resample="episode"``, the default) or anew for every observation, the reset's
    included (``resample="step"``). Give one of ``columns`` and ``n``. Refuses an env whose
    ``obs`` is not ``"surface"``. Generator: ``default_rng([seed, DROP_KEY])`` at
    ``reset(seed=seed)``, continued by ``reset(seed=None)``.
    """

    def __init__(self, env: gym.Env, columns: Any = None, n: int | None = None,
                 resample: str = "episode", fill: float = -1.0) -> None:  # fmt: skip
        gym.utils.RecordConstructorArgs.__init__(self, columns=columns, n=n,
                                                 resample=resample, fill=fill)  # fmt: skip
        gym.ObservationWrapper.__init__(self, env)
        self.width = _surface_width(env, env.observation_space)
        self._fixed, self.n, self.resample, self.fill = _drop_params(columns, n, resample, fill,
                                                                     self.width)  # fmt: skip
        droppable = self._fixed if self._fixed is not None else np.ones(self.width, bool)
        self.observation_space = _drop_space(env.observation_space, droppable, self.fill)
        self._rng: np.random.Generator | None = None
        self._mask = self._fixed if self._fixed is not None else np.zeros(self.width, bool)

    @property
    def dropped(self) -> np.ndarray:
        """Which columns the last observation dropped (a ``(W,)`` bool mask, a copy)."""
        return self._mask.copy()

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:  # fmt: skip
        obs, info = self.env.reset(seed=seed, options=options)
        self._rng = _next_rng(self._rng, seed, DROP_KEY)
        if self._fixed is None:  # a new episode's columns, or the reset's own draw
            self._mask = _draw_columns(self._rng, self.width, self.n)
        return self.observation(obs), info

    def step(self, action: Any) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        if self._fixed is None and self.resample == "step":
            self._mask = _draw_columns(self._generator(), self.width, self.n)
        return self.observation(obs), reward, terminated, truncated, info

    def observation(self, observation: np.ndarray) -> np.ndarray:
        """``observation`` with the current dropped columns (draws nothing)."""
        return _drop(observation, self._mask, self.width, self.fill)

    def _generator(self) -> np.random.Generator:
        if self._rng is None:
            self._rng = np.random.default_rng()
        return self._rng


def _drop_params(columns: Any, n: Any, resample: Any, fill: Any,
                 width: int) -> tuple[np.ndarray | None, int, str, float]:  # fmt: skip
    """The checked parameters of the dropped columns: the fixed mask (or None), n, resample,
    fill."""
    resample = _choice("resample", resample, DROP_RESAMPLES)
    if not _is_number(fill) or not np.isfinite(fill):
        raise ValueError(f"fill: got {fill!r}, expected a finite number")
    if (columns is None) == (n is None):
        raise ValueError(
            f"columns, n: got columns={columns!r} and n={n!r}, expected exactly one of them "
            "(a fixed set of columns, or how many to draw)"
        )
    if columns is not None:
        expected = f"distinct integers in [0, {width - 1}] (the surface's columns)"
        values = list(np.atleast_1d(np.asarray(columns, dtype=object)))
        if (not all(_is_int(c) and 0 <= c < width for c in values)
                or len(set(map(int, values))) != len(values)):  # fmt: skip
            raise ValueError(f"columns: got {columns!r}, expected {expected}")
        mask = np.zeros(width, bool)
        mask[[int(c) for c in values]] = True
        return mask, int(mask.sum()), resample, float(fill)
    if not _is_int(n) or not 0 <= n <= width:
        raise ValueError(f"n: got {n!r}, expected an integer in [0, {width}] (the columns)")
    return None, int(n), resample, float(fill)


def _draw_columns(rng: np.random.Generator, width: int, n: int) -> np.ndarray:
    """A mask of ``n`` distinct columns of ``width``, drawn from ``rng``."""
    mask = np.zeros(width, bool)
    mask[rng.choice(width, n, replace=False)] = True
    return mask


# ---------------------------------------------------------------------- vector env


class _PerEnvVectorWrapper(VectorWrapper):
    """What the vector disturbances share: each env's generator, seeded as a single env
    inside ``SyncVectorEnv`` is seeded, and which envs restart their episodes at a reset or
    a step, under each autoreset mode. A subclass fills the hooks (``_obs_restart``,
    ``_obs_step``, ``_act``, ``_act_restart``); an observation wrapper sets
    ``transforms_obs`` and keeps the last batch it returned (a masked reset returns the
    other envs' last observations, as ``SyncVectorEnv`` does)."""

    rng_key: ClassVar[int | None] = None
    transforms_obs: ClassVar[bool] = False

    def __init__(self, env: VectorEnv) -> None:
        super().__init__(env)
        mode = env.metadata.get("autoreset_mode", AutoresetMode.NEXT_STEP)
        try:
            self.autoreset_mode = AutoresetMode(mode)
        except ValueError:
            raise ValueError(
                f"env.metadata['autoreset_mode']: got {mode!r}, expected a "
                "gymnasium.vector.AutoresetMode"
            ) from None
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._autoreset = np.zeros(self.num_envs, bool)  # NEXT_STEP: reset at the next step
        self._last: np.ndarray | None = None

    # hooks ---------------------------------------------------------------------------

    def _obs_restart(self, rows: np.ndarray, obs: np.ndarray) -> np.ndarray:
        """The envs ``rows`` start an episode whose first observations are ``obs``."""
        return obs

    def _obs_step(self, rows: np.ndarray, obs: np.ndarray) -> np.ndarray:
        """The envs ``rows`` stepped to the observations ``obs``."""
        return obs

    def _act_restart(self, rows: np.ndarray) -> None:
        """The envs ``rows`` start an episode (their action buffers restart)."""

    def _act(self, actions: Any, stepped: np.ndarray) -> tuple[Any, Callable[[], None] | None]:
        """The actions passed on for ``actions`` (the envs of ``stepped`` step; the others
        reset instead), and what to record once the step has gone through."""
        return actions, None

    def _rng(self, i: int) -> np.random.Generator:
        if self._rngs[i] is None:
            self._rngs[i] = np.random.default_rng()
        return self._rngs[i]

    # the API -------------------------------------------------------------------------

    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:  # fmt: skip
        """Reset the envs (those of ``options["reset_mask"]`` alone, if given), seeding the
        wrapper's generators as the env seeds its envs, and restart their buffers."""
        n = self.num_envs
        mask = None if options is None else options.get("reset_mask")
        obs, info = self.env.reset(seed=seed, options=None if options is None else dict(options))
        rows = np.arange(n) if mask is None else np.flatnonzero(np.asarray(mask, bool))
        if self.rng_key is not None:
            seeds = _env_seeds(seed, n)
            for i in rows:
                self._rngs[i] = _next_rng(self._rngs[i], seeds[i], self.rng_key)
        self._autoreset[rows] = False
        self._act_restart(rows)
        if not self.transforms_obs:
            return obs, info
        if self._last is None or mask is None:
            out = np.array(obs, dtype=self.single_observation_space.dtype, copy=True)
        else:
            out = self._last.copy()
        out[rows] = self._obs_restart(rows, obs[rows])
        self._last = out.copy()
        return out, info

    def step(self, actions: Any) -> tuple[Any, Any, Any, Any, dict[str, Any]]:
        """Step the envs; the envs that reset in this step (their autoreset) restart their
        buffers."""
        n = self.num_envs
        next_step = self.autoreset_mode == AutoresetMode.NEXT_STEP
        fresh = self._autoreset.copy() if next_step else np.zeros(n, bool)
        inner, commit = self._act(actions, ~fresh)
        obs, rewards, terminated, truncated, info = self.env.step(inner)
        ended = np.logical_or(terminated, truncated)
        if commit is not None:
            commit()
        same_step = self.autoreset_mode == AutoresetMode.SAME_STEP
        restart = ended if same_step else fresh
        self._autoreset = ended.copy()
        restarted = np.flatnonzero(restart)
        if not self.transforms_obs:
            self._act_restart(restarted)
            return obs, rewards, terminated, truncated, info
        out = np.empty(obs.shape, dtype=self.single_observation_space.dtype)
        stepped = np.flatnonzero(~restart)
        out[stepped] = self._obs_step(stepped, obs[stepped])
        if same_step and restarted.size:
            final = info["final_obs"]
            last = self._obs_step(restarted, np.stack([final[i] for i in restarted]))
            final = final.copy()
            for j, i in enumerate(restarted):
                final[i] = last[j]
            info = {**info, "final_obs": final}
        self._act_restart(restarted)
        out[restarted] = self._obs_restart(restarted, obs[restarted])
        self._last = out.copy()
        return out, rewards, terminated, truncated, info


class VectorObservationNoise(_PerEnvVectorWrapper):
    """:class:`ObservationNoise` for a vector env: env ``i``'s observations get what a single
    env's :class:`ObservationNoise` inside ``SyncVectorEnv`` gives them (its own generator,
    seeded ``default_rng([seed_i, NOISE_KEY])``, one draw per observation returned, a
    ``SAME_STEP`` final observation included)."""

    rng_key = NOISE_KEY
    transforms_obs = True

    def __init__(self, env: VectorEnv, std: float | np.ndarray, clip: bool = True) -> None:
        super().__init__(env)
        box = _float_box("single_observation_space", env.single_observation_space)
        self.std = _std(std, box.shape)
        self.clip = _flag("clip", clip)
        self._low, self._high = box.low, box.high
        self.single_observation_space = _noise_space(box, self.std, self.clip)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)

    def _noisy(self, rows: np.ndarray, obs: np.ndarray) -> np.ndarray:
        shape = self._low.shape
        z = np.empty((rows.size, *shape))
        for j, i in enumerate(rows):
            z[j] = self._rng(i).standard_normal(shape)
        return _add_noise(obs, z, self.std, self._low, self._high, self.clip,
                          self.single_observation_space.dtype)  # fmt: skip

    _obs_step = _noisy
    _obs_restart = _noisy


class VectorObservationDelay(_PerEnvVectorWrapper):
    """:class:`ObservationDelay` for a vector env (``start="zeros"``: the vector form of
    ``gymnasium.wrappers.DelayObservation``, which Gymnasium lacks): env ``i`` shows its
    observation of ``delay`` steps ago in its episode, ``o[0]`` or zeros before that. The
    observations wait in a ring of ``delay`` slots per env."""

    transforms_obs = True

    def __init__(self, env: VectorEnv, delay: int, start: str = "reset") -> None:
        super().__init__(env)
        self.delay = _count("delay", delay)
        self.start = _choice("start", start, DELAY_STARTS)
        box = _box("single_observation_space", env.single_observation_space)
        self._zero = create_zero_array(box)
        self._ring = np.zeros((self.delay, self.num_envs, *box.shape), box.dtype)
        self._slot = np.zeros(self.num_envs, np.int64)

    def _obs_restart(self, rows: np.ndarray, obs: np.ndarray) -> np.ndarray:
        if self.delay == 0:
            return obs
        self._ring[:, rows] = obs if self.start == "reset" else self._zero
        self._slot[rows] = 0
        return self._obs_step(rows, obs)

    def _obs_step(self, rows: np.ndarray, obs: np.ndarray) -> np.ndarray:
        if self.delay == 0:
            return obs
        slot = self._slot[rows]
        out = self._ring[slot, rows]  # a copy (advanced indexing)
        self._ring[slot, rows] = obs
        self._slot[rows] = (slot + 1) % self.delay
        return out


class VectorActionLag(_PerEnvVectorWrapper):
    """:class:`ActionLag` for a vector env: env ``i`` applies its action of ``lag`` steps ago
    in its episode (``initial`` before that). Under ``NEXT_STEP`` the action given at the
    step that resets an env is not recorded (the env ignores it, and ``SyncVectorEnv`` does
    not pass it to the single wrapper). The actions wait in a ring of ``lag`` slots per env;
    what the envs applied last is :attr:`last_applied` (``(num_envs, n_zones)``)."""

    def __init__(self, env: VectorEnv, lag: int, initial: str | Any = "first") -> None:
        super().__init__(env)
        self.lag = _count("lag", lag)
        self._initial = _lag_initial(initial, env.single_action_space)
        self.initial = initial
        self._shape = (self.num_envs, *env.single_action_space.shape)
        self._ring = np.zeros((self.lag, *self._shape))
        self._first = np.zeros(self._shape)
        self._pos = np.zeros(self.num_envs, np.int64)  # actions recorded in the episode
        self.last_applied: np.ndarray | None = None

    def _act_restart(self, rows: np.ndarray) -> None:
        self._pos[rows] = 0

    def _act(self, actions: Any, stepped: np.ndarray) -> tuple[Any, Callable[[], None] | None]:
        a = _checked_actions(actions, self._shape, "actions")
        if self.lag == 0:
            self.last_applied = a
            return a, None
        rows = np.arange(self.num_envs)
        slot = self._pos % self.lag
        if self._initial is None:  # "first"
            default = np.where((self._pos == 0)[:, None], a, self._first)
        else:
            default = np.broadcast_to(self._initial, self._shape)
        applied = np.where((self._pos >= self.lag)[:, None], self._ring[slot, rows], default)
        applied = np.where(stepped[:, None], applied, a)  # a resetting env ignores it

        def commit() -> None:
            go = np.flatnonzero(stepped)
            if self._initial is None:
                starts = go[self._pos[go] == 0]
                self._first[starts] = a[starts]
            self._ring[slot[go], go] = a[go]
            self._pos[go] += 1
            self.last_applied = applied

        return applied, commit


class VectorStuckZone(vector_wrappers.TransformAction):
    """:class:`StuckZone` for a vector env: zone ``zone`` of every env's action is ``value``
    (``gymnasium.wrappers.vector.TransformAction``; float64 actions passed on)."""

    def __init__(self, env: VectorEnv, zone: int, value: float) -> None:
        low, _, _ = _action_kind(env.single_action_space)
        self.zone = _zone(zone, low.shape[0])
        self.value = float(_action_value("value", value, env.single_action_space, self.zone))
        super().__init__(env, self._stick)

    def _stick(self, actions: Any) -> np.ndarray:
        return _stick(actions, self.zone, self.value)


class VectorLiftGain(vector_wrappers.TransformAction):
    """:class:`LiftGain` for a vector env: every env's action becomes ``low + gain * (a -
    low)`` (discrete: rounded to whole rows; ``gymnasium.wrappers.vector.TransformAction``)."""

    def __init__(self, env: VectorEnv, gain: float | Any) -> None:
        low, _, self._discrete = _action_kind(env.single_action_space)
        self.gain = _gain(gain, low.shape[0])
        self._low = low
        super().__init__(env, self._scale)

    def _scale(self, actions: Any) -> np.ndarray:
        return _scale(actions, self._low, self.gain, self._discrete)


class VectorDropColumns(_PerEnvVectorWrapper):
    """:class:`DropColumns` for a vector env: env ``i`` drops the columns a single
    :class:`DropColumns` inside ``SyncVectorEnv`` drops (its own generator, seeded
    ``default_rng([seed_i, DROP_KEY])``; drawn at each of its resets, autoresets included, or
    for each of its observations); :attr:`dropped` is each env's mask of the columns its last
    observation dropped (``(num_envs, W)`` bool)."""

    rng_key = DROP_KEY
    transforms_obs = True

    def __init__(self, env: VectorEnv, columns: Any = None, n: int | None = None,
                 resample: str = "episode", fill: float = -1.0) -> None:  # fmt: skip
        super().__init__(env)
        self.width = _surface_width(env, env.single_observation_space)
        self._fixed, self.n, self.resample, self.fill = _drop_params(columns, n, resample, fill,
                                                                     self.width)  # fmt: skip
        droppable = self._fixed if self._fixed is not None else np.ones(self.width, bool)
        self.single_observation_space = _drop_space(env.single_observation_space, droppable,
                                                    self.fill)  # fmt: skip
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        base = self._fixed if self._fixed is not None else np.zeros(self.width, bool)
        self.dropped = np.repeat(base[None], self.num_envs, axis=0)

    def _redraw(self, rows: np.ndarray) -> None:
        for i in rows:
            self.dropped[i] = _draw_columns(self._rng(i), self.width, self.n)

    def _obs_restart(self, rows: np.ndarray, obs: np.ndarray) -> np.ndarray:
        if self._fixed is None:
            self._redraw(rows)
        return _drop(obs, self.dropped[rows], self.width, self.fill)

    def _obs_step(self, rows: np.ndarray, obs: np.ndarray) -> np.ndarray:
        if self._fixed is None and self.resample == "step":
            self._redraw(rows)
        return _drop(obs, self.dropped[rows], self.width, self.fill)


#: the disturbances' names in a suite file (seg_env.agents.suites) -> their vector wrappers
DISTURBANCES = {
    "observation_noise": VectorObservationNoise,
    "observation_delay": VectorObservationDelay,
    "action_lag": VectorActionLag,
    "stuck_zone": VectorStuckZone,
    "lift_gain": VectorLiftGain,
    "drop_columns": VectorDropColumns,
}


def wrap(envs: Any, disturbances: tuple[dict[str, Any], ...] | list) -> Any:
    """``envs`` inside the vector wrappers of ``disturbances``, the first innermost."""
    for entry in disturbances:
        if not isinstance(entry, dict) or entry.get("kind") not in DISTURBANCES:
            raise ValueError(f"disturbances: got {entry!r}, expected {{kind: one of "
                             f"{list(DISTURBANCES)}, <parameters>}}")  # fmt: skip
        params = {k: v for k, v in entry.items() if k != "kind"}
        try:
            envs = DISTURBANCES[entry["kind"]](envs, **params)
        except TypeError as err:
            raise ValueError(f"disturbances: {entry['kind']}: {err}") from None
    return envs
