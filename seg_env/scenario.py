"""Scenarios: frozen dataclasses built from YAML files (the bundled ``configs/scenarios/`` and
the user's ``SEG_ENV_SCENARIOS`` folders), validated.

Every problem in a scenario is reported as a ``ValueError`` of the form
``"<source>: <field>: got <value>, expected <what>"``.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from seg_env.codes import BUILTIN_SPECIES
from seg_env.lattice import disk_axial, disk_row_widths
from seg_env.resources import scenario_files

PROFILE_SHAPES = ("uniform", "wall_layer", "parabolic", "linear", "cosine")
INITIAL_METHODS = ("pour", "layered", "explicit")
#: The values of ``dynamics.fall``, the default (``Dynamics.fall``) first: the order in which
#: the report's tables list them.
FALL_MODES = ("rigid", "synchronous", "lowest_first", "synchronous_drop", "unzip")


def available_scenarios() -> list[str]:
    """Names of the scenarios: the bundled ones and those of ``SEG_ENV_SCENARIOS``'s folders
    (:func:`seg_env.resources.scenario_files`)."""
    return list(scenario_files())


@dataclass(frozen=True)
class FrictionProfile:
    """Lift across the container width (paper Fig 13): largest in the middle, held back by the
    walls.

    ``amplitude`` is the centre lift h in rows; ``edge_ratio`` the lift at the walls as a
    fraction of h; ``shape`` how it falls from centre to wall: ``wall_layer`` lifts the
    ``wall_layer`` columns next to each wall by ``edge_ratio`` × h and the rest by h; the
    others fall smoothly across the whole half-width (``uniform`` ignores edge_ratio).
    """

    shape: str = "wall_layer"
    amplitude: int = 3  # rows, the centre lift h
    edge_ratio: float = 0.34  # lift at the walls / lift at the centre
    wall_layer: int = 4  # columns next to each wall that friction holds back (wall_layer only)

    def __post_init__(self) -> None:
        if self.shape not in PROFILE_SHAPES:
            raise _fail("", "container.profile.shape", self.shape, f"one of {PROFILE_SHAPES}")
        _int("", "container.profile.amplitude", self.amplitude, minimum=0)
        _float("", "container.profile.edge_ratio", self.edge_ratio, 0.0, 1.0)
        _int("", "container.profile.wall_layer", self.wall_layer, minimum=1)

    def attenuation(self, width: int) -> np.ndarray:
        """Factor in [edge_ratio, 1] per inner column, shape ``(width,)`` float64."""
        u = (np.arange(width) + 0.5 - width / 2.0) / (width / 2.0)  # -1 .. 1 across the width
        u = np.abs(u)
        if self.shape == "uniform":
            return np.ones(width)
        if self.shape == "wall_layer":
            column = np.arange(width)
            fall = ((column < self.wall_layer) | (column >= width - self.wall_layer)) * 1.0
            return 1.0 - (1.0 - self.edge_ratio) * fall
        if self.shape == "parabolic":
            fall = u**2
        elif self.shape == "linear":
            fall = u
        else:  # cosine
            fall = 1.0 - np.cos(0.5 * np.pi * u)
        return 1.0 - (1.0 - self.edge_ratio) * fall

    def lift(self, width: int, amplitude: int | None = None) -> np.ndarray:
        """Integer lift per inner column, rows, shape ``(width,)`` int64 (rounded half up)."""
        h = self.amplitude if amplitude is None else amplitude
        return np.floor(h * self.attenuation(width) + 0.5).astype(np.int64)


@dataclass(frozen=True)
class Container:
    """Inner ``width`` columns by ``height`` rows; walls and ``headroom`` rows come on top."""

    width: int = 55  # inner columns
    height: int = 60  # inner rows
    headroom: int = 10  # empty rows above the inner height; bounds every lift
    profile: FrictionProfile = field(default_factory=FrictionProfile)

    def __post_init__(self) -> None:
        _int("", "container.width", self.width)
        _int("", "container.height", self.height)
        _int("", "container.headroom", self.headroom)
        if not isinstance(self.profile, FrictionProfile):
            raise _fail("", "container.profile", self.profile, "a FrictionProfile")
        _check_profile(self.profile, self.width, self.headroom, "")


@dataclass(frozen=True)
class ParticleGroup:
    """``count`` particles of one species: the lattice disk of squared radius ``r2``."""

    species: str
    species_id: int  # 1 small, 2 medium, 3 large, 4.. further species
    r2: int
    count: int
    positions: tuple[tuple[int, int], ...] | None = None  # inner (row, col) of centres

    def __post_init__(self) -> None:
        if not isinstance(self.species, str) or not self.species:
            raise _fail("", "particles.species", self.species, "a species name")
        _int("", f"particles[{self.species}].species_id", self.species_id)
        _int("", f"particles[{self.species}].r2", self.r2, minimum=0)
        _int("", f"particles[{self.species}].count", self.count)
        if self.positions is not None and len(self.positions) != self.count:
            raise _fail("", f"particles[{self.species}].count", self.count,
                        f"{len(self.positions)} (the positions)")  # fmt: skip

    @property
    def cells(self) -> int:
        """Cells per particle."""
        return len(disk_axial(self.r2))


@dataclass(frozen=True)
class InitialState:
    """How the bed is made: ``pour``, ``layered`` (intruders on the floor) or ``explicit``."""

    method: str = "pour"
    pour_rate: int = 8  # particles dropped per sub-step
    max_substeps: int = 200_000  # cap on the sub-steps of making the bed
    pour_width: int = 0  # columns of the pour's source, centred; 0: the whole width

    def __post_init__(self) -> None:
        if self.method not in INITIAL_METHODS:
            raise _fail("", "initial.method", self.method, f"one of {INITIAL_METHODS}")
        _int("", "initial.pour_rate", self.pour_rate)
        _int("", "initial.max_substeps", self.max_substeps)
        _int("", "initial.pour_width", self.pour_width, minimum=0)

    def source_columns(self, width: int) -> tuple[int, int]:
        """First and last inner column (0-based) of the pour's source in a container of
        ``width`` columns: the ``pour_width`` middle ones, or all of them."""
        w = width if self.pour_width == 0 else min(self.pour_width, width)
        first = (width - w) // 2
        return first, first + w - 1


@dataclass(frozen=True)
class Dynamics:
    """Rule parameters of the fall (see docs/model.md)."""

    restitution: float = 0.5  # rebound speed / impact speed (times the mass factor)
    friction: float = 0.0  # probability that a collision brings the particle to rest (the DEM's
    # rebound: docs/model.md, Knobs; the first release's 0.2 is a row of the sensitivity table)
    max_speed: int = 3000  # rows of fall; a cap on the speed a fall gains: a drag-free fall
    # of about this many rows reaches a 1 mm glass bead's terminal speed in air (docs/model.md,
    # Knobs), so no fall inside a container meets it (the capped fall: 8, a sensitivity row)
    fall: str = "rigid"  # calibrated (docs/model.md); "synchronous" is the paper's own update
    quiet_substeps: int = 3  # K: a cycle ends after K sub-steps in which nothing moved
    max_substeps: int = 2000  # cap on the sub-steps of one cycle
    angle_of_repose: float = 24.0  # degrees: surface grains flow down steeper slopes
    # the probability, per sub-step of flight, that a falling intruder (a multi-cell particle)
    # stays where it is while the small grains around it fall on, so that they fill the room
    # it leaves under it (void filling); 0 is off, the default; 0.5 is the value set against
    # the DEM, an option (docs/model.md, Intruder lag). Rigid falls only.
    intruder_lag: float = 0.0

    def __post_init__(self) -> None:
        _float("", "dynamics.restitution", self.restitution, 0.0, 1.0)
        _float("", "dynamics.friction", self.friction, 0.0, 1.0)
        _int("", "dynamics.max_speed", self.max_speed)
        if self.fall not in FALL_MODES:
            raise _fail("", "dynamics.fall", self.fall, f"one of {FALL_MODES}")
        _int("", "dynamics.quiet_substeps", self.quiet_substeps)
        _int("", "dynamics.max_substeps", self.max_substeps)
        _float("", "dynamics.angle_of_repose", self.angle_of_repose, 0.0, 60.0)
        _float("", "dynamics.intruder_lag", self.intruder_lag, 0.0, 0.95)


@dataclass(frozen=True)
class Scenario:
    """A container, its particles, how they are placed and the rules they follow."""

    name: str
    container: Container
    particles: tuple[ParticleGroup, ...]
    initial: InitialState = field(default_factory=InitialState)
    dynamics: Dynamics = field(default_factory=Dynamics)
    cycles: int = 200  # cycles of a default run
    description: str = ""
    source: str = "<dict>"

    def __post_init__(self) -> None:
        for name, value, cls in (("container", self.container, Container),
                                 ("initial", self.initial, InitialState),
                                 ("dynamics", self.dynamics, Dynamics)):  # fmt: skip
            if not isinstance(value, cls):
                raise _fail(self.source, name, value, f"a {cls.__name__}")
        if not isinstance(self.name, str):
            raise _fail(self.source, "name", self.name, "a string")
        if not self.particles or not all(isinstance(g, ParticleGroup) for g in self.particles):
            raise _fail(self.source, "particles", self.particles, "ParticleGroups")
        _check_fit(self.source, self.container, self.particles)
        if self.initial.method == "explicit":
            for i, g in enumerate(self.particles):
                if g.positions is None:
                    raise _fail(self.source, f"particles[{i}].positions", None,
                                "positions (explicit)")  # fmt: skip
        _int(self.source, "cycles", self.cycles, minimum=0)

    @property
    def n_particles(self) -> int:
        """Number of particles of all species."""
        return sum(g.count for g in self.particles)

    def lift_profile(self, amplitude: int | None = None) -> np.ndarray:
        """The container's lift per inner column at centre amplitude h (default: its own)."""
        return self.container.profile.lift(self.container.width, amplitude)

    def with_profile(self, **changes: Any) -> Scenario:
        """A copy with the friction profile's fields changed (shape, amplitude, edge_ratio);
        every dataclass checks itself, so a bad value is a ValueError here too."""
        profile = dataclasses.replace(self.container.profile, **changes)
        container = dataclasses.replace(self.container, profile=profile)
        return dataclasses.replace(self, container=container)

    def with_dynamics(self, **changes: Any) -> Scenario:
        """A copy with rule parameters of ``dynamics`` changed (checked like the YAML's)."""
        return dataclasses.replace(self, dynamics=dataclasses.replace(self.dynamics, **changes))


# ---------------------------------------------------------------------------------- loading


def _fail(source: str, name: str, value: Any, expected: str) -> ValueError:
    where = f"{source}: " if source else ""
    return ValueError(f"{where}{name}: got {value!r}, expected {expected}")


def _int(source: str, name: str, value: Any, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        what = "a positive integer" if minimum == 1 else f"an integer >= {minimum}"
        raise _fail(source, name, value, what)
    return int(value)


def _float(source: str, name: str, value: Any, lo: float, hi: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not lo <= value <= hi:
        raise _fail(source, name, value, f"a number in [{lo}, {hi}]")
    return float(value)


def _mapping(source: str, name: str, value: Any, allowed: tuple[str, ...]) -> dict:
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise _fail(source, name, value, "a mapping")
    for key in value:
        if key not in allowed:
            raise _fail(source, f"{name}.{key}" if name else key, key, f"one of {list(allowed)}")
    return dict(value)


def _fields(cls: type) -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(cls))


def _check_profile(profile: FrictionProfile, width: int, headroom: int, source: str) -> None:
    """The profile's checks that need its container (its own fields check themselves)."""
    if profile.amplitude > headroom:
        raise _fail(source, "container.profile.amplitude", profile.amplitude,
                    f"a lift of at most the headroom, {headroom} rows")  # fmt: skip
    if profile.shape == "wall_layer" and 2 * profile.wall_layer > width:
        raise _fail(source, "container.profile.wall_layer", profile.wall_layer,
                    f"at most half the width, {width // 2} columns")  # fmt: skip


def _build(where: str, cls: type, **fields: Any) -> Any:
    """``cls(**fields)``, its own ValueError prefixed with ``where`` (the source file)."""
    try:
        return cls(**fields)
    except ValueError as err:
        if where and not str(err).startswith(f"{where}: "):
            raise ValueError(f"{where}: {err}") from None
        raise


def _container(source: str, raw: Any) -> Container:
    data = _mapping(source, "container", raw, _fields(Container))
    pdata = _mapping(source, "container.profile", data.pop("profile", None),
                     _fields(FrictionProfile))  # fmt: skip
    profile = _build(source, FrictionProfile, **pdata)
    return _build(source, Container, **data, profile=profile)


def _groups(source: str, raw: Any) -> tuple[ParticleGroup, ...]:
    if not isinstance(raw, list) or not raw:
        raise _fail(source, "particles", raw, "a non-empty list of {species, count}")
    custom: dict[str, tuple[int, int]] = {}
    groups = []
    for i, item in enumerate(raw):
        name = f"particles[{i}]"
        data = _mapping(source, name, item, ("species", "r2", "count", "positions"))
        species = data.get("species")
        if not isinstance(species, str) or not species:
            raise _fail(source, f"{name}.species", species, "a species name")
        if species in BUILTIN_SPECIES:
            species_id, r2 = BUILTIN_SPECIES[species]
            if "r2" in data and data["r2"] != r2:
                raise _fail(source, f"{name}.r2", data["r2"], f"{r2} for species {species!r}")
        elif "r2" in data or species in custom:
            if species not in custom:
                r2 = _int(source, f"{name}.r2", data["r2"], minimum=0)
                custom[species] = (len(BUILTIN_SPECIES) + 1 + len(custom), r2)
            species_id, r2 = custom[species]
            if "r2" in data and data["r2"] != r2:
                raise _fail(source, f"{name}.r2", data["r2"], f"{r2} for species {species!r}")
        else:
            raise _fail(
                source, f"{name}.species", species, f"one of {list(BUILTIN_SPECIES)} or an r2"
            )
        positions = data.get("positions")
        if positions is not None:
            if not isinstance(positions, list) or not all(
                isinstance(p, (list, tuple)) and len(p) == 2 for p in positions
            ):
                raise _fail(source, f"{name}.positions", positions, "a list of [row, col]")
            positions = tuple(
                (
                    _int(source, f"{name}.positions[{j}].row", p[0], 0),
                    _int(source, f"{name}.positions[{j}].col", p[1], 0),
                )
                for j, p in enumerate(positions)
            )
            count = _int(source, f"{name}.count", data.get("count", len(positions)))
            if count != len(positions):
                raise _fail(source, f"{name}.count", count, f"{len(positions)} (the positions)")
        else:
            count = _int(source, f"{name}.count", data.get("count"))
        groups.append(_build(source, ParticleGroup, species=species, species_id=species_id,
                             r2=r2, count=count, positions=positions))  # fmt: skip
    return tuple(groups)


def _check_fit(source: str, container: Container, groups: tuple[ParticleGroup, ...]) -> None:
    area = container.width * container.height
    cells = sum(g.count * g.cells for g in groups)
    if cells > area:
        raise _fail(source, "particles", f"{cells} cells", f"at most {area} (width x height)")
    for i, g in enumerate(groups):
        span = max(disk_row_widths(g.r2)) + 1
        rows = len(disk_row_widths(g.r2))
        if span > container.width or rows > container.height:
            raise _fail(
                source,
                f"particles[{i}].r2",
                g.r2,
                f"a particle at most {container.width - 1} columns wide and "
                f"{container.height} rows high",
            )


def scenario_from_dict(data: Mapping[str, Any], source: str = "<dict>") -> Scenario:
    """Build a :class:`Scenario` from a mapping (the parsed YAML); every dataclass validates
    itself in ``__post_init__``, and the errors name the source."""
    top = _mapping(source, "", data, _fields(Scenario)[:-1])
    name = top.get("name", Path(source).stem if source != "<dict>" else "custom")
    container = _container(source, top.get("container"))
    groups = _groups(source, top.get("particles"))
    idata = _mapping(source, "initial", top.get("initial"), _fields(InitialState))
    ddata = _mapping(source, "dynamics", top.get("dynamics"), _fields(Dynamics))
    return _build(
        source,
        Scenario,
        name=name,
        container=container,
        particles=groups,
        initial=_build(source, InitialState, **idata),
        dynamics=_build(source, Dynamics, **ddata),
        cycles=top.get("cycles", Scenario.cycles),
        description=str(top.get("description", "")),
        source=source,
    )


def load_scenario(spec: str | os.PathLike | Mapping[str, Any] | Scenario) -> Scenario:
    """A scenario from a bundled name, a YAML path or a mapping."""
    if isinstance(spec, Scenario):
        return spec
    if isinstance(spec, Mapping):
        return scenario_from_dict(spec)
    text = str(spec)
    path: Path | Traversable = Path(text)
    if not (text.endswith((".yaml", ".yml")) or Path(text).is_file()):
        named = scenario_files()
        if text not in named:
            raise ValueError(
                f"scenario: got {text!r}, expected a YAML file or one of {list(named)}"
            )
        path = named[text]
    if not path.is_file():
        raise ValueError(
            f"scenario: got {text!r}, expected an existing YAML file or one of "
            f"{available_scenarios()}"
        )
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        raise ValueError(f"{path}: not valid YAML: {err}") from None
    return scenario_from_dict(data if data is not None else {}, source=str(path))
