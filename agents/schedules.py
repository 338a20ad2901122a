"""Fixed excitation schedules behind one policy interface, shared with SB3's models.

Every schedule has ``predict(obs, state=None, episode_start=None, deterministic=True)`` and
returns ``(actions, state)`` as an SB3 model does: ``obs`` is one observation or a batch, and
``state`` carries the per-env cycle counters (reset where ``episode_start`` is True). A
schedule commands lifts in rows at the env's zone centres; :meth:`Schedule.to_action` turns
them into the env's action (continuous or discrete), so every schedule works in both modes.
"""

from __future__ import annotations

from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from seg_env.resources import bundled, user_dir

#: The schedules' parameters (package data: the repo's ``configs/agents/schedules.yaml``).
CONFIG = bundled("agents", "schedules.yaml")


class Schedule:
    """Base class: subclasses give ``lifts(cycle, obs)`` in rows per zone."""

    def __init__(self, n_zones: int, max_lift: int, action_mode: str = "continuous") -> None:
        self.n_zones = n_zones
        self.max_lift = max_lift
        self.action_mode = action_mode
        half = max((n_zones - 1) / 2.0, 1.0)
        self.zone_position = (np.arange(n_zones) - (n_zones - 1) / 2.0) / half  # -1 .. 1
        self.env_index = 0

    def lifts(self, cycle: int, obs: np.ndarray) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    def to_action(self, rows: np.ndarray) -> np.ndarray:
        """Commanded rows per zone -> the env's action, inside its space."""
        rows = np.clip(rows, 0.0, self.max_lift)
        if self.action_mode == "discrete":
            return np.floor(rows + 0.5).astype(np.int64)
        return (rows / self.max_lift * 2.0 - 1.0).astype(np.float32)

    def predict(self, obs: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        obs = np.asarray(obs)
        single = obs.ndim == 1 or (obs.ndim > 1 and not self._batched(obs))
        batch = obs[None] if single else obs
        n = batch.shape[0]
        cycles = np.zeros(n, np.int64) if state is None else np.asarray(state, np.int64).copy()
        if episode_start is not None:
            cycles[np.asarray(episode_start, bool).reshape(n)] = 0
        rows = []
        for i in range(n):
            self.env_index = i  # which env of the batch lifts() is asked for
            rows.append(self.to_action(self.lifts(int(cycles[i]), batch[i])))
        actions = np.stack(rows)
        cycles += 1
        return (actions[0] if single else actions), cycles

    def _batched(self, obs: np.ndarray) -> bool:
        return obs.ndim in (2, 4)  # (n, features) or (n, 3, H, W)


class Uniform(Schedule):
    def __init__(self, *args: Any, lift: float = 3.0, **kw: Any) -> None:
        super().__init__(*args, **kw)
        self.lift = lift

    def lifts(self, cycle: int, obs: np.ndarray) -> np.ndarray:
        return np.full(self.n_zones, self.lift)


class Profile(Schedule):
    """A fixed parabolic profile from ``centre`` (middle) to ``wall`` (outer zones)."""

    def __init__(self, *args: Any, centre: float = 4.0, wall: float = 1.0, **kw: Any) -> None:
        super().__init__(*args, **kw)
        self.profile = centre + (wall - centre) * self.zone_position**2

    def lifts(self, cycle: int, obs: np.ndarray) -> np.ndarray:
        return self.profile


class CentrePeaked(Profile):
    """A profile peaked in the middle (its defaults in configs/agents/schedules.yaml)."""


class Inverse(Profile):
    """Lift the walls more than the middle (against the wall-friction profile)."""

    def __init__(self, *args: Any, centre: float = 0.0, wall: float = 5.0, **kw: Any) -> None:
        super().__init__(*args, centre=centre, wall=wall, **kw)


class Ramp(Schedule):
    """Uniform amplitude going linearly from ``start`` to ``end`` over ``cycles``, then held."""

    def __init__(self, *args: Any, start: float = 1.0, end: float = 5.0, cycles: int = 200,
                 **kw: Any) -> None:  # fmt: skip
        super().__init__(*args, **kw)
        self.start, self.end, self.cycles = start, end, max(int(cycles), 1)

    def lifts(self, cycle: int, obs: np.ndarray) -> np.ndarray:
        f = min(cycle / self.cycles, 1.0)
        return np.full(self.n_zones, self.start + (self.end - self.start) * f)


class Pulsed(Schedule):
    """``on_cycles`` cycles at ``lift``, then ``off_cycles`` cycles at ``rest``, repeated."""

    def __init__(self, *args: Any, lift: float = 5.0, rest: float = 0.0, on_cycles: int = 3,
                 off_cycles: int = 7, **kw: Any) -> None:  # fmt: skip
        super().__init__(*args, **kw)
        self.lift, self.rest, self.on = lift, rest, int(on_cycles)
        self.period = int(on_cycles) + int(off_cycles)

    def lifts(self, cycle: int, obs: np.ndarray) -> np.ndarray:
        return np.full(self.n_zones, self.lift if cycle % self.period < self.on else self.rest)


class RandomLifts(Schedule):
    """Each zone uniform in ``[low, high]`` rows. After :meth:`seed_episodes` (the harness
    calls it with the episodes' seeds) each env draws from its own generator, seeded by
    ``(seed, episode seed)``, so an episode's lifts do not depend on which envs share its
    batch; otherwise one generator seeded by ``seed`` serves the whole batch."""

    def __init__(self, *args: Any, low: float = 0.0, high: float = 5.0, seed: int = 0,
                 **kw: Any) -> None:  # fmt: skip
        super().__init__(*args, **kw)
        self.low, self.high, self.seed = low, high, int(seed)
        self.rng = np.random.default_rng(seed)
        self.rngs: list[np.random.Generator] = []

    def seed_episodes(self, seeds: list[int]) -> None:
        self.rngs = [np.random.default_rng([self.seed, int(s)]) for s in seeds]

    def lifts(self, cycle: int, obs: np.ndarray) -> np.ndarray:
        rng = self.rngs[self.env_index] if self.rngs else self.rng
        return rng.uniform(self.low, self.high, self.n_zones)


class Feedback(Schedule):
    """React to the observed segregation index S (the `features` observation, index -2):
    when the intruders are above the small particles (S > target) lift the walls harder and
    the centre less (the inverse profile, which turns the convection round); otherwise lift
    evenly at ``base``."""

    def __init__(self, *args: Any, gain: float = 8.0, base: float = 2.0, target: float = 0.0,
                 **kw: Any) -> None:  # fmt: skip
        super().__init__(*args, **kw)
        self.gain, self.base, self.target = gain, base, target

    def _batched(self, obs: np.ndarray) -> bool:
        return obs.ndim == 2

    def lifts(self, cycle: int, obs: np.ndarray) -> np.ndarray:
        if obs.ndim != 1:
            raise ValueError("feedback: expected the env's 'features' observation")
        error = float(obs[-2]) - self.target
        shape = self.zone_position**2 * 2.0 - 1.0  # -1 at the centre, +1 at the walls
        return self.base + self.gain * max(error, 0.0) * shape


SCHEDULES: dict[str, tuple[type[Schedule], str]] = {
    "uniform": (Uniform, "uniform"),
    "centre_peaked": (CentrePeaked, "centre_peaked"),
    "inverse": (Inverse, "inverse"),
    "ramp_up": (Ramp, "ramp_up"),
    "ramp_down": (Ramp, "ramp_down"),
    "pulsed": (Pulsed, "pulsed"),
    "random": (RandomLifts, "random"),
    "feedback": (Feedback, "feedback"),
}


def schedule_params(path: Path | Traversable = CONFIG) -> dict[str, dict]:
    """The parameters of every schedule, from ``configs/agents/schedules.yaml``."""
    data = yaml.safe_load(path.read_text()) or {}
    unknown = set(data) - set(SCHEDULES)
    if unknown:
        raise ValueError(f"{path}: got schedules {sorted(unknown)}, expected {list(SCHEDULES)}")
    return data


#: Schedules found by ``seg-env sweep``: each entry names its ``family`` (a schedule above),
#: its ``params`` and the ``env`` it was tuned for; ``seg-env evaluate`` and ``benchmark`` (and
#: so ``make baselines``) take them by name. The release ships some (:data:`BUNDLED_TUNED`);
#: ``seg-env sweep`` writes to the user folder's file (:func:`user_tuned_file`), and readers
#: merge the two, the user's entries winning.
BUNDLED_TUNED = bundled("agents", "tuned_schedules.yaml")
TUNED_NAME = "tuned_schedules.yaml"
TUNED_KEYS = ("family", "params", "env", "sweep", "tuning_score", "rescore")


def user_tuned_file() -> Path:
    """The tuned-schedules file of the user folder (``$SEG_ENV_HOME``, see
    :mod:`seg_env.resources`), where ``seg-env sweep`` writes."""
    return user_dir() / TUNED_NAME


def tuned_schedules(path: Path | None = None) -> dict[str, dict]:
    """The tuned schedules: those of ``path`` alone when given, else the bundled file's merged
    with the user folder's (the user's entries win). A missing file has none."""
    if path is None:
        merged = _tuned_file(BUNDLED_TUNED)
        merged.update(_tuned_file(user_tuned_file()))
        return merged
    return _tuned_file(Path(path))


def _tuned_file(path: Path | Traversable) -> dict[str, dict]:
    if not path.is_file():
        return {}
    data = yaml.safe_load(path.read_text()) or {}
    for name, entry in data.items():
        if not isinstance(entry, dict):
            raise ValueError(f"{path}: {name}: got {entry!r}, expected a mapping")
        unknown = set(entry) - set(TUNED_KEYS)
        if unknown:
            raise ValueError(f"{path}: {name}.{sorted(unknown)[0]}: unknown key, expected one "
                             f"of {list(TUNED_KEYS)}")  # fmt: skip
        if entry.get("family") not in SCHEDULES or name in SCHEDULES:
            raise ValueError(f"{path}: {name}.family: got {entry.get('family')!r}, expected "
                             f"one of {list(SCHEDULES)} (and a name of its own)")  # fmt: skip
    return data


def available_schedules(env_id: str | None = None) -> list[str]:
    """The built-in schedules, then the tuned ones (those tuned for ``env_id`` when given)."""
    tuned = [n for n, e in tuned_schedules().items() if env_id is None or e.get("env") == env_id]
    return [*SCHEDULES, *tuned]


def make_schedule(name: str, env: Any, **overrides: Any) -> Schedule:
    """The schedule ``name`` for ``env`` (a Gymnasium env or vector env; its unwrapped env
    gives ``n_zones``, ``max_lift`` and ``action_mode``), with its configured parameters: a
    built-in one (``configs/agents/schedules.yaml``) or a tuned one (:func:`tuned_schedules`)."""
    tuned = tuned_schedules() if name not in SCHEDULES else {}
    if name not in SCHEDULES and name not in tuned:
        raise ValueError(f"schedule: got {name!r}, expected one of {available_schedules()}")
    base = env.unwrapped  # the single and the native vector env have the same attributes
    if name in tuned:
        cls, key = SCHEDULES[tuned[name]["family"]]
        params = {**schedule_params().get(key, {}), **tuned[name].get("params", {}),
                  **overrides}  # fmt: skip
    else:
        cls, key = SCHEDULES[name]
        params = {**schedule_params().get(key, {}), **overrides}
    return cls(base.n_zones, base.max_lift, base.action_mode, **params)
