"""Rules drawn per episode: the envs' ``randomize`` option.

``randomize`` names a distribution for each rule parameter to vary, in two sections: fields of
:class:`~seg_env.scenario.Dynamics` (the fall rule among them) and of the lift profile
(:class:`~seg_env.scenario.FrictionProfile`: ``shape`` and ``edge_ratio``)::

    dynamics:
      restitution: {uniform: [0.3, 0.7]}
      fall: {choice: [rigid, unzip, synchronous_drop]}
      quiet_substeps: {fixed: 2}
    profile:
      edge_ratio: {uniform: [0.2, 0.5]}

- ``uniform: [low, high]``: a float drawn uniformly in [low, high) (an integer field: an
  integer in [low, high]);
- ``choice: [a, b, ...]``: one of the values, equally likely;
- ``fixed: value``: always that value (no draw).

A dict or the path of a YAML file holding one. It is checked when the env is made: an unknown
section or parameter, an unknown kind, an empty range or an empty choice, or a value the
parameter's own validation refuses (both ends of a range, every choice) is a ``ValueError``
that names it.

Draws come from a generator of the env's own, ``numpy.random.default_rng([seed,
RANDOMIZE_KEY])`` made at ``reset(seed=seed)`` and continued by ``reset(seed=None)``, not from
the env's ``np_random`` (which draws the start bed and the lattice's stream): so the start beds
are those of the env without ``randomize``, and the native vector env (env ``i`` seeded as a
single env with ``seed + i``) equals ``SyncVectorEnv`` bit for bit. The parameters are drawn in
a fixed order (section, then parameter name), one draw per ``uniform`` or ``choice``.
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml
from gymnasium.spaces import Box
from gymnasium.vector import VectorWrapper
from gymnasium.vector.utils import batch_space

from seg_env.scenario import Dynamics, FrictionProfile

#: a fixed key that keeps the draws' generator apart from every other seeded by the same seed
RANDOMIZE_KEY = 0x52414E44  # "RAND"
SECTIONS = {"dynamics": Dynamics, "profile": FrictionProfile}
#: the profile's fields that change an env's lift (the centre lift comes from the action)
PROFILE_FIELDS = ("shape", "edge_ratio")
KINDS = ("uniform", "choice", "fixed")


@dataclass(frozen=True)
class Distribution:
    """One parameter's distribution: ``kind`` (``KINDS``) over ``values`` (``(low, high)`` for
    uniform, the choices, or the one fixed value)."""

    kind: str
    values: tuple
    integer: bool = False  # an integer field: uniform draws integers in [low, high]

    def draw(self, rng: np.random.Generator) -> Any:
        if self.kind == "fixed":
            return self.values[0]
        if self.kind == "choice":
            return self.values[int(rng.integers(len(self.values)))]
        low, high = self.values
        if self.integer:
            return int(rng.integers(low, high + 1))
        return float(rng.uniform(low, high))


@dataclass(frozen=True)
class Randomization:
    """The checked ``randomize`` option: ``(section, parameter) -> Distribution``, in draw
    order."""

    distributions: tuple[tuple[str, str, Distribution], ...]

    @property
    def context_size(self) -> int:
        """How many numbers :func:`context_of` gives: one per drawn (non-fixed) parameter."""
        return sum(dist.kind != "fixed" for _, _, dist in self.distributions)

    def draw(self, rng: np.random.Generator) -> dict[str, dict[str, Any]]:
        """One episode's values: ``{"dynamics": {...}, "profile": {...}}`` (only the named
        parameters, every section present)."""
        drawn: dict[str, dict[str, Any]] = {s: {} for s in SECTIONS}
        for section, name, dist in self.distributions:
            drawn[section][name] = dist.draw(rng)
        return drawn

    def values_of(self, dynamics: Dynamics, profile: FrictionProfile) -> dict[str, dict[str, Any]]:
        """What :meth:`draw` would have drawn to give these rules: the named parameters' values
        in ``dynamics`` and ``profile`` (an env restored from a saved state reports its rules
        so, as ``info["randomized"]``)."""
        rules = {"dynamics": dynamics, "profile": profile}
        drawn: dict[str, dict[str, Any]] = {s: {} for s in SECTIONS}
        for section, name, _ in self.distributions:
            drawn[section][name] = getattr(rules[section], name)
        return drawn


def next_generator(rng: np.random.Generator | None, seed: int | None) -> np.random.Generator:
    """The draws' generator after a reset with ``seed``: a new one from ``seed`` and
    ``RANDOMIZE_KEY``; ``seed=None`` continues ``rng`` (a fresh unseeded one the first time)."""
    if seed is not None:
        return np.random.default_rng([int(seed), RANDOMIZE_KEY])
    return rng if rng is not None else np.random.default_rng()


def generator_state(rng: np.random.Generator | None) -> dict | None:
    """The draws' generator's state for a saved env state (``None``: none made yet)."""
    return None if rng is None else copy.deepcopy(rng.bit_generator.state)


def generator_from(state: dict | None) -> np.random.Generator | None:
    """A draws' generator in the state :func:`generator_state` saved."""
    if state is None:
        return None
    rng = np.random.default_rng()
    rng.bit_generator.state = copy.deepcopy(state)
    return rng


def parse_randomize(spec: Mapping[str, Any] | str | Path | None,
                    base: Dynamics | None = None,
                    profile: FrictionProfile | None = None) -> Randomization | None:  # fmt: skip
    """``spec`` (a mapping, or the path of a YAML file) checked into a :class:`Randomization`;
    ``None`` stays ``None``. Each value is checked against the parameter's own validation, over
    ``base`` and ``profile`` (the env's scenario's)."""
    if spec is None:
        return None
    where = "randomize"
    if isinstance(spec, (str, Path)):
        path = Path(spec)
        if not path.is_file():
            raise ValueError(f"randomize: got {str(spec)!r}, expected a mapping or a YAML file")
        where = f"{path}: randomize"
        spec = yaml.safe_load(path.read_text()) or {}
    if not isinstance(spec, Mapping):
        raise ValueError(f"{where}: got {spec!r}, expected a mapping of sections "
                         f"{list(SECTIONS)}")  # fmt: skip
    unknown = set(spec) - set(SECTIONS)
    if unknown:
        raise ValueError(f"{where}: got sections {sorted(unknown)}, expected some of "
                         f"{list(SECTIONS)}")  # fmt: skip
    bases = {"dynamics": base or Dynamics(), "profile": profile or FrictionProfile()}
    out = []
    for section in SECTIONS:
        params = spec.get(section)
        params = {} if params is None else params
        if not isinstance(params, Mapping):
            raise ValueError(f"{where}.{section}: got {params!r}, expected a mapping of "
                             "parameters to distributions")  # fmt: skip
        fields = {f.name: f for f in dataclasses.fields(SECTIONS[section])}
        allowed = PROFILE_FIELDS if section == "profile" else tuple(fields)
        for name in sorted(params):
            label = f"{where}.{section}.{name}"
            if name not in allowed:
                raise ValueError(f"{label}: unknown parameter, expected one of {list(allowed)}")
            kind = fields[name].type
            dist = _distribution(label, params[name], kind in ("int", int))
            for value in _ends(dist):
                try:
                    dataclasses.replace(bases[section], **{name: value})
                except (ValueError, TypeError) as err:
                    raise ValueError(f"{label}: {value!r} is refused by the parameter: "
                                     f"{err}") from None  # fmt: skip
            out.append((section, name, _typed(dist, kind)))
    return Randomization(tuple(out))


def _distribution(label: str, given: Any, integer: bool) -> Distribution:
    """One parameter's ``{kind: values}`` checked."""
    if not isinstance(given, Mapping) or len(given) != 1 or next(iter(given)) not in KINDS:
        raise ValueError(f"{label}: got {given!r}, expected one of {{uniform: [low, high]}}, "
                         "{choice: [values]} or {fixed: value}")  # fmt: skip
    kind, values = next(iter(given.items()))
    if kind == "fixed":
        return Distribution("fixed", (values,), integer)
    if not isinstance(values, (list, tuple)):
        raise ValueError(f"{label}.{kind}: got {values!r}, expected a list")
    if kind == "choice":
        if not values:
            raise ValueError(f"{label}.choice: got an empty list, expected at least one value")
        return Distribution("choice", tuple(values), integer)
    numbers = len(values) == 2 and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) for v in values
    )
    if not numbers:
        raise ValueError(f"{label}.uniform: got {values!r}, expected [low, high], two numbers")
    low, high = values
    if not (low < high if not integer else low <= high):
        raise ValueError(f"{label}.uniform: got [{low}, {high}], an empty range "
                         "(expected low < high)")  # fmt: skip
    if integer and not (float(low).is_integer() and float(high).is_integer()):
        raise ValueError(f"{label}.uniform: got [{low}, {high}], expected whole numbers")
    return Distribution("uniform", (int(low), int(high)) if integer else (float(low), float(high)),
                        integer)  # fmt: skip


def _typed(dist: Distribution, kind: Any) -> Distribution:
    """``dist`` with its choices and fixed value in the field's own type (a float field's
    ``0`` becomes ``0.0``), so that every draw of a parameter has one type."""
    if dist.kind == "uniform" or kind not in ("float", float, "int", int):
        return dist
    cast = float if kind in ("float", float) else int
    return dataclasses.replace(dist, values=tuple(cast(v) for v in dist.values))


def _ends(dist: Distribution) -> tuple:
    """The values to check against the parameter's validation: both ends, or every choice."""
    return dist.values


# ------------------------------------------------------------------ the values in the observation


def context_of(randomization: Randomization, drawn: dict[str, dict[str, Any]]) -> np.ndarray:
    """The drawn values as numbers in [0, 1], one per drawn (non-fixed) parameter in draw order:
    a uniform draw as its place in the range, a choice as its index over the last index (0 when
    there is one choice)."""
    values = []
    for section, name, dist in randomization.distributions:
        value = drawn[section][name]
        if dist.kind == "choice" and value not in dist.values:
            raise ValueError(f"randomize.{section}.{name}: got {value!r}, expected one of "
                             f"{list(dist.values)} (not drawn by it)")  # fmt: skip
        if dist.kind == "uniform":
            low, high = dist.values
            if not low <= value <= high:
                raise ValueError(f"randomize.{section}.{name}: got {value!r}, expected a value "
                                 f"in [{low}, {high}] (not drawn by it)")  # fmt: skip
            values.append((value - low) / (high - low) if high > low else 0.0)
        elif dist.kind == "choice":
            last = len(dist.values) - 1
            values.append(dist.values.index(value) / last if last else 0.0)
    return np.asarray(values, np.float32)


def _context_space(space: Any, k: int) -> Any:
    """``space`` (a 1-D float Box) with ``k`` entries in [0, 1] appended."""
    if not isinstance(space, Box) or len(space.shape) != 1 or space.dtype != np.float32:
        raise ValueError(f"observation space: got {space}, expected a 1-D float32 Box "
                         "(obs='features' or 'surface')")  # fmt: skip
    return Box(np.concatenate([space.low, np.zeros(k, np.float32)]),
               np.concatenate([space.high, np.ones(k, np.float32)]), dtype=np.float32)  # fmt: skip


def _randomization(env: Any) -> Randomization:
    randomization = getattr(env.unwrapped, "randomize", None)
    if randomization is None:
        raise ValueError("randomize: the env has none; make it with randomize=... to observe "
                         "its draws")  # fmt: skip
    return randomization


class ObserveRandomized(gym.Wrapper):
    """The option that puts an episode's drawn rules in the observation, for contextual or
    system-identifying controllers: the observation gains :func:`context_of` the values drawn at
    its reset (``info["randomized"]``), in [0, 1]. The env must have ``randomize`` and a 1-D
    float observation (``features`` or ``surface``). To restore a saved state through the
    wrapper, reset with ``options={"state": state}``: that reset reports the restored rules,
    which the context takes (a ``set_state`` on the env inside is not seen by the wrapper)."""

    def __init__(self, env: Any) -> None:
        super().__init__(env)
        self.randomization = _randomization(env)
        k = self.randomization.context_size
        self.observation_space = _context_space(env.observation_space, k)
        self.context = np.zeros(k, np.float32)

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict]:
        obs, info = self.env.reset(**kwargs)
        if "randomized" in info:
            self.context = context_of(self.randomization, info["randomized"])
        return np.concatenate([obs, self.context]), info

    def step(self, action: Any) -> tuple:
        obs, reward, terminated, truncated, info = self.env.step(action)
        return np.concatenate([obs, self.context]), reward, terminated, truncated, info


class VectorObserveRandomized(VectorWrapper):
    """:class:`ObserveRandomized` for a vector env: each env's observation gains the values
    drawn at its last reset, autoresets included (``SAME_STEP``'s ``final_obs`` keeps the ended
    episode's); equal to `SyncVectorEnv` of the single wrapper."""

    def __init__(self, env: Any) -> None:
        super().__init__(env)
        self.randomization = _randomization(env)
        k = self.randomization.context_size
        self.single_observation_space = _context_space(env.single_observation_space, k)
        self.observation_space = batch_space(self.single_observation_space, env.num_envs)
        self.context = np.zeros((env.num_envs, k), np.float32)

    def _take(self, info: dict) -> None:
        if "randomized" not in info:
            return
        for i in np.flatnonzero(info["_randomized"]):
            drawn = {s: {k: v[i] for k, v in info["randomized"][s].items()
                         if not k.startswith("_")} for s in SECTIONS}  # fmt: skip
            self.context[i] = context_of(self.randomization, drawn)

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict]:
        obs, info = self.env.reset(**kwargs)
        self._take(info)
        return np.concatenate([obs, self.context], axis=1), info

    def step(self, actions: Any) -> tuple:
        obs, rewards, terminated, truncated, info = self.env.step(actions)
        if "final_obs" in info:
            for i in np.flatnonzero(info["_final_obs"]):
                info["final_obs"][i] = np.concatenate([info["final_obs"][i], self.context[i]])
        self._take(info)
        return np.concatenate([obs, self.context], axis=1), rewards, terminated, truncated, info
