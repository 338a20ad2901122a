"""Generalisation suites: named train, validation and test distributions with fixed seed sets.

A suite is a YAML file of ``configs/suites/`` (or a path)::

    description: train on the rigid fall, test on the two others
    task: mixing                       # the newest id of this task
    train:      {seeds: [30000, 30999]}
    validation: {seeds: [31000, 31199]}
    test:
      unzip:            {seeds: [31200, 31399], randomize: {dynamics: {fall: {fixed: unzip}}}}
      synchronous_drop: {seeds: [31400, 31599], randomize: {dynamics: {fall: {fixed: ...}}}}

Each split has ``seeds`` (a closed range ``[first, last]``, from 30000 on: the harness's ranges
are training 0-9999, evaluation 10000-19999, sweeps 20000-29999), and optionally ``randomize``
(the envs' option, ``seg_env.envs.randomize``), ``scenario`` (another start bed, run in a batch
of its own) and ``disturbances`` (a list of ``{kind: ..., <parameters>}``, the vector wrappers
of ``seg_env.envs.disturbances``: ``DISTURBANCES``). The splits' seed sets must not overlap. A
bad key, value or overlap is a ``ValueError`` that names it (exit code 2 from the CLI).

The validation split is the in-distribution one: it is for choosing checkpoints and
hyperparameters, and its score is the in-distribution score that each test split's is compared
with (the generalisation gap, in-distribution minus test).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from seg_env.envs.disturbances import wrap
from seg_env.resources import bundled

SUITE_SEED_BASE = 30_000
SUITE_KEYS = ("description", "task", "train", "validation", "test")
SPLIT_KEYS = ("seeds", "randomize", "scenario", "disturbances")


@dataclass(frozen=True)
class Split:
    """One split: its role (train, validation or test), seed range and env changes."""

    name: str
    role: str
    seeds: range
    randomize: dict[str, Any] | None = None
    scenario: str | None = None
    disturbances: tuple[dict[str, Any], ...] = field(default=())

    def env_kwargs(self) -> dict[str, Any]:
        """The env keyword arguments this split adds (``randomize``, ``scenario``)."""
        out: dict[str, Any] = {}
        if self.randomize is not None:
            out["randomize"] = self.randomize
        if self.scenario is not None:
            out["scenario"] = self.scenario
        return out

    def planner_kwargs(self) -> dict[str, Any]:
        """What ``mpc:fresh`` may know of the split: its start bed, not its drawn rules."""
        return {"scenario": self.scenario} if self.scenario is not None else {}

    def first(self, n: int) -> list[int]:
        """The first ``n`` seeds of the split (all of them when it has fewer)."""
        return list(self.seeds[:n])


@dataclass(frozen=True)
class Suite:
    name: str
    task: str
    description: str
    splits: tuple[Split, ...]

    @property
    def train(self) -> Split:
        return next(s for s in self.splits if s.role == "train")

    @property
    def validation(self) -> Split:
        return next(s for s in self.splits if s.role == "validation")

    @property
    def tests(self) -> list[Split]:
        return [s for s in self.splits if s.role == "test"]


def available_suites() -> list[str]:
    """The bundled suites' names."""
    folder = bundled("suites")
    return sorted(p.name[: -len(".yaml")] for p in folder.iterdir() if p.name.endswith(".yaml"))


def load_suite(name: str | Path) -> Suite:
    """A bundled suite by name, or a suite file by path, checked."""
    path = Path(name)
    if path.suffix in (".yaml", ".yml") or path.is_file():
        if not path.is_file():
            raise ValueError(f"suite: got {str(name)!r}, no such file")
        text, label = path.read_text(), path.stem
    elif str(name) in available_suites():
        text, label = bundled("suites", f"{name}.yaml").read_text(), str(name)
    else:
        raise ValueError(f"suite: got {str(name)!r}, expected one of {available_suites()} or a "
                         "suite file")  # fmt: skip
    return parse_suite(yaml.safe_load(text) or {}, label)


def parse_suite(data: Any, name: str) -> Suite:
    """A suite from its YAML mapping (``name``: for the messages), checked."""
    from seg_env.envs.registry import newest_ids

    if not isinstance(data, dict):
        raise ValueError(f"suite {name}: got {data!r}, expected a mapping")
    unknown = set(data) - set(SUITE_KEYS)
    if unknown:
        raise ValueError(f"suite {name}: got keys {sorted(unknown)}, expected some of "
                         f"{list(SUITE_KEYS)}")  # fmt: skip
    task = data.get("task", "mixing")
    if task not in newest_ids():
        raise ValueError(f"suite {name}: task: got {task!r}, expected one of "
                         f"{sorted(newest_ids())}")  # fmt: skip
    for key in ("train", "validation", "test"):
        if key not in data:
            raise ValueError(f"suite {name}: {key}: missing, expected a split")
    tests = data["test"]
    if not isinstance(tests, dict) or not tests:
        raise ValueError(f"suite {name}: test: got {tests!r}, expected a mapping of named "
                         "splits")  # fmt: skip
    splits = [_split(name, "train", "train", data["train"], task),
              _split(name, "validation", "validation", data["validation"], task)]  # fmt: skip
    splits += [_split(name, str(k), "test", v, task) for k, v in tests.items()]
    names = [s.name for s in splits]
    if len(set(names)) != len(names):
        raise ValueError(f"suite {name}: split names repeat: {names}")
    for i, a in enumerate(splits):
        for b in splits[i + 1 :]:
            if a.seeds.start <= b.seeds.stop - 1 and b.seeds.start <= a.seeds.stop - 1:
                raise ValueError(
                    f"suite {name}: the seeds of {a.name} ({a.seeds.start}..{a.seeds.stop - 1})"
                    f" and {b.name} ({b.seeds.start}..{b.seeds.stop - 1}) overlap"
                )
    return Suite(name, task, str(data.get("description", "")), tuple(splits))


def _split(suite: str, name: str, role: str, data: Any, task: str) -> Split:
    label = f"suite {suite}: {name if role != 'test' else 'test.' + name}"
    if not isinstance(data, dict):
        raise ValueError(f"{label}: got {data!r}, expected a mapping with seeds")
    unknown = set(data) - set(SPLIT_KEYS)
    if unknown:
        raise ValueError(f"{label}: got keys {sorted(unknown)}, expected some of "
                         f"{list(SPLIT_KEYS)}")  # fmt: skip
    seeds = data.get("seeds")
    ok = (isinstance(seeds, list) and len(seeds) == 2
          and all(isinstance(s, int) and not isinstance(s, bool) for s in seeds)
          and SUITE_SEED_BASE <= seeds[0] <= seeds[1])  # fmt: skip
    if not ok:
        raise ValueError(f"{label}: seeds: got {seeds!r}, expected [first, last], integers from "
                         f"{SUITE_SEED_BASE} on, first <= last")  # fmt: skip
    disturbances = data.get("disturbances") or []
    if not isinstance(disturbances, list):
        raise ValueError(f"{label}: disturbances: got {disturbances!r}, expected a list")
    split = Split(name, role, range(seeds[0], seeds[1] + 1), data.get("randomize"),
                  data.get("scenario"), tuple(dict(d) if isinstance(d, dict) else d
                                              for d in disturbances))  # fmt: skip
    _check_envs(label, split, task)
    return split


def _check_envs(label: str, split: Split, task: str) -> None:
    """Make the split's env once (its randomize and scenario checked by the env) and wrap it
    with its disturbances (each checked by its wrapper)."""
    from seg_env.envs.registry import env_kwargs_of, newest_ids
    from seg_env.envs.vector import VibratoryBedVectorEnv

    try:
        envs = VibratoryBedVectorEnv(num_envs=1, **{**env_kwargs_of(newest_ids()[task]),
                                                    **split.env_kwargs()})  # fmt: skip
        wrap(envs, split.disturbances)
    except ValueError as err:
        raise ValueError(f"{label}: {err}") from None


# ------------------------------------------------------------------ scoring a suite


def baselines(suite: Suite, mpc_k: int, mpc_h: int) -> list[str]:
    """Every baseline of the suite's task: its schedules, its shipped models, and the mpc in
    both stream modes (``mpc:clairvoyant`` knows each episode's true rules and stream;
    ``mpc:fresh`` plans with the nominal rules and a fresh stream)."""
    from seg_env.agents.ppo import shipped_models
    from seg_env.agents.schedules import available_schedules
    from seg_env.envs.registry import newest_ids

    env_id = newest_ids()[suite.task]
    models = [name for name in shipped_models() if name.startswith(f"ppo-{suite.task}-")]
    return [*available_schedules(env_id), *models, f"mpc:clairvoyant:{mpc_k}:{mpc_h}",
            f"mpc:fresh:{mpc_k}:{mpc_h}"]  # fmt: skip


def normalised(episodes: list, policy: str, low: float, top: float) -> tuple[float, float]:
    """A policy's mean return on a split mapped from ``low`` (random's mean: 0) to ``top``
    (the clairvoyant mpc's: 1), and the half-width of its 95 % interval on that scale."""
    from seg_env.agents.harness import ci95

    mean, half = ci95([e.episode_return for e in episodes if e.policy == policy])
    scale = top - low if top != low else float("nan")
    return (mean - low) / scale, abs(half / scale)


def run_suite(suite: Suite, policies: list[str], n_seeds: int, max_cycles: int, out: Path,
              on: Any, run_benchmark: Any) -> tuple[str, list[Path]]:  # fmt: skip
    """Every policy on the first ``n_seeds`` seeds of every split (the benchmark protocol per
    split, into ``out/<split>/``), then ``out/suite.md``: each policy's normalised score per
    split (0: random, 1: the clairvoyant mpc, on that split), the in-distribution score (the
    validation split's) and each test split's generalisation gap (in-distribution minus test).
    ``run_benchmark``: :func:`seg_env.agents.cli.run_benchmark` (passed in: the CLI imports
    this module)."""
    from seg_env.agents import harness
    from seg_env.envs.registry import newest_ids

    env_id = newest_ids()[suite.task]
    oracle = next((p for p in policies if p.startswith("mpc:clairvoyant")), None)
    if "random" not in policies or oracle is None:
        raise ValueError("policies: a suite's scores need `random` and an `mpc:clairvoyant` "
                         f"among them, got {policies}")  # fmt: skip
    scores: dict[str, dict[str, tuple[float, float]]] = {}
    written: list[Path] = []
    names: list[str] = []
    for split in suite.splits:
        rows, files = run_benchmark(env_id, policies, split.first(n_seeds), max_cycles,
                                    out / split.name, on, split=split)  # fmt: skip
        written += files
        episodes = harness.read_episodes(out / split.name / "episodes.csv")
        means = {r["policy"]: r["_return"] for r in rows}
        top = next(v for k, v in means.items() if k.startswith("mpc:clairvoyant"))
        names = [r["policy"] for r in rows] if not names else names
        for policy in means:
            score = normalised(episodes, policy, means["random"], top)
            scores.setdefault(policy, {})[split.name] = score
    tests = [s.name for s in suite.tests]
    header = ["policy", *(s.name for s in suite.splits), "in-distribution",
              *(f"gap: {t}" for t in tests)]  # fmt: skip
    lines = [
        f"# Suite `{suite.name}`: {suite.description}",
        "",
        f"{env_id}; the first {n_seeds} seeds of each split, {max_cycles} cycles. Scores "
        "are normalised on each split from the `random` schedule's mean return (0) to "
        "the clairvoyant mpc's (1), ± the 95 % interval of the mean on that scale; the "
        "in-distribution score is the validation split's, and a gap is it minus a test "
        "split's. `mpc:clairvoyant` knows each episode's true rules and random stream; "
        "`mpc:fresh` plans with the nominal rules and a fresh stream. Each split's own "
        "table and plots (median, IQM, intervals) are in its folder.",
        "",
        "| " + " | ".join(header) + " |",
        "| " + " | ".join("---" for _ in header) + " |",
    ]
    for policy in names:
        row = scores[policy]
        cells = [f"{row[s.name][0]:.2f} ± {row[s.name][1]:.2f}" for s in suite.splits]
        inside = row[suite.validation.name][0]
        gaps = [f"{inside - row[t][0]:+.2f}" for t in tests]
        lines.append("| " + " | ".join([policy, *cells, f"{inside:.2f}", *gaps]) + " |")
    splits = [f"- `{s.name}` ({s.role}): seeds {s.seeds.start}..{s.seeds.stop - 1}"
              + (f"; randomize {s.randomize}" if s.randomize else "")
              + (f"; scenario {s.scenario}" if s.scenario else "")
              + (f"; disturbances {list(s.disturbances)}" if s.disturbances else "")
              for s in suite.splits]  # fmt: skip
    text = "\n".join(lines + ["", "Splits:", "", *splits, ""])
    out.mkdir(parents=True, exist_ok=True)
    (out / "suite.md").write_text(text)
    return text, [out / "suite.md", *written]
