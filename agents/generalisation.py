"""`make generalisation`: does domain randomisation help PPO out of distribution?

PPO is trained with the zoo config under two conditions, on the same training seeds and env
seeds (``configs/agents/generalisation.yaml``): ``nominal`` (the scenario's rules, as
``seg-env train --suite fall_rule`` trains) and ``randomised`` (the material drawn per episode).
Every model, every schedule and the clairvoyant mpc are then scored on every split of two
suites (:func:`seg_env.agents.suites.run_suite`, the benchmark protocol per split), and the
section "Generalisation" of ``docs/benchmarks.md`` is written from those numbers: each
condition's normalised score per split, the generalisation gaps, and the paired difference
of the two conditions with its interval, worded by what it shows.

The trainings and every benchmark task are kept in ``runs/cache`` (:func:`seg_env.cache.
resumable`): an interrupted run goes on where it stopped.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from seg_env import cache
from seg_env.agents import harness
from seg_env.agents.cli import run_benchmark
from seg_env.agents.report import GENERALISATION, split_at_generalisation, train_kept
from seg_env.agents.schedules import available_schedules
from seg_env.agents.suites import SUITE_SEED_BASE, Suite, load_suite, run_suite
from seg_env.backend import Backend
from seg_env.envs.registry import newest_ids
from seg_env.resources import bundled

ROOT = Path(__file__).resolve().parent.parent
CONFIG = bundled("agents", "generalisation.yaml")
DOC = ROOT / "docs" / "benchmarks.md"
CONFIG_KEYS = ("task", "suites", "training_seeds", "env_seed", "timesteps", "conditions",
               "evaluation")  # fmt: skip
EVALUATION_KEYS = ("seeds", "max_cycles", "schedules", "mpc_k", "mpc_h")


def load_config(path: str | Path | Any = CONFIG) -> dict[str, Any]:
    """The run's configuration, checked (a ``ValueError`` names a bad key or value)."""
    source = Path(path) if isinstance(path, str) else path
    data = yaml.safe_load(source.read_text()) or {}
    label = getattr(source, "name", str(source))
    if not isinstance(data, dict):
        raise ValueError(f"{label}: got {data!r}, expected a mapping with {list(CONFIG_KEYS)}")
    unknown = set(data) - set(CONFIG_KEYS)
    missing = [k for k in CONFIG_KEYS if k not in data]
    if unknown or missing:
        raise ValueError(f"{label}: got keys {sorted(data)}, expected {list(CONFIG_KEYS)}")
    if not isinstance(data["task"], str) or data["task"] not in newest_ids():
        raise ValueError(f"{label}: task: got {data['task']!r}, expected one of "
                         f"{sorted(newest_ids())}")  # fmt: skip
    suites = data["suites"]
    if not (isinstance(suites, list) and suites and all(isinstance(x, str) for x in suites)):
        raise ValueError(f"{label}: suites: got {suites!r}, expected a list of suite names or "
                         "files")  # fmt: skip
    seeds = data["training_seeds"]
    if not (isinstance(seeds, list) and seeds and all(_count(x, 0) for x in seeds)
            and len(set(seeds)) == len(seeds)):  # fmt: skip
        raise ValueError(f"{label}: training_seeds: got {seeds!r}, expected distinct integers "
                         ">= 0")  # fmt: skip
    if not _count(data["env_seed"], SUITE_SEED_BASE):
        raise ValueError(f"{label}: env_seed: got {data['env_seed']!r}, expected an integer >= "
                         f"{SUITE_SEED_BASE} (a suite's seeds)")  # fmt: skip
    if data["timesteps"] is not None and not _count(data["timesteps"], 1):
        raise ValueError(f"{label}: timesteps: got {data['timesteps']!r}, expected null (the zoo "
                         "config's) or a positive integer")  # fmt: skip
    conditions = data["conditions"]
    if not isinstance(conditions, dict) or len(conditions) != 2:
        raise ValueError(f"{label}: conditions: got {conditions!r}, expected two named "
                         "conditions (without and with randomisation)")  # fmt: skip
    for i, (name, condition) in enumerate(conditions.items()):
        if not isinstance(condition, dict) or set(condition) != ({"randomize"} if i else set()):
            wanted = ("`{randomize: ...}` (the second condition randomises)" if i
                      else "`{}` (the first condition is the scenario's rules)")  # fmt: skip
            raise ValueError(f"{label}: conditions.{name}: got {condition!r}, expected {wanted}")
        if i:
            _check_randomize(label, name, condition["randomize"], data["task"])
    evaluation = data["evaluation"]
    if not isinstance(evaluation, dict) or set(evaluation) != set(EVALUATION_KEYS):
        raise ValueError(f"{label}: evaluation: got {evaluation!r}, expected the keys "
                         f"{list(EVALUATION_KEYS)}")  # fmt: skip
    for key in ("seeds", "max_cycles", "mpc_k", "mpc_h"):
        if not _count(evaluation[key], 1):
            raise ValueError(f"{label}: evaluation.{key}: got {evaluation[key]!r}, expected a "
                             "positive integer")  # fmt: skip
    schedules = evaluation["schedules"]
    if schedules != "all" and not (isinstance(schedules, list)
                                   and all(isinstance(x, str) for x in schedules)):  # fmt: skip
        raise ValueError(f"{label}: evaluation.schedules: got {schedules!r}, expected `all` or a "
                         "list of schedule names")  # fmt: skip
    return data


def _count(value: Any, least: int) -> bool:
    """``value`` is an integer (not a bool) of at least ``least``."""
    return isinstance(value, int) and not isinstance(value, bool) and value >= least


def _check_randomize(label: str, name: str, spec: Any, task: str) -> None:
    """The randomised condition's ``randomize``, checked by the env before any training."""
    from seg_env.envs.registry import env_kwargs_of
    from seg_env.envs.vector import VibratoryBedVectorEnv

    try:
        VibratoryBedVectorEnv(num_envs=1, **{**env_kwargs_of(newest_ids()[task]),
                                             "randomize": spec})  # fmt: skip
    except ValueError as err:
        raise ValueError(f"{label}: conditions.{name}: {err}") from None


def check_training_seeds(config: dict[str, Any], suites: list[Suite]) -> None:
    """The training envs' seeds (``env_seed + 1000 s + i``, i below 1000) overlap no validation
    or test split of the scored suites."""
    for seed in config["training_seeds"]:
        first = config["env_seed"] + 1000 * seed
        for suite in suites:
            for split in suite.splits:
                if (
                    split.role != "train"
                    and first < split.seeds.stop
                    and split.seeds.start <= (first + 999)
                ):
                    raise ValueError(
                        f"env_seed: training seed {seed}'s env seeds {first}..{first + 999} "
                        f"overlap suite {suite.name}'s {split.name} split "
                        f"({split.seeds.start}..{split.seeds.stop - 1})"
                    )


def suite_of(config: dict[str, Any], name: str) -> Suite:
    """A suite of the run, checked against the config's task."""
    suite = load_suite(name)
    if suite.task != config["task"]:
        raise ValueError(f"suites: {name} is of the {suite.task} task, expected "
                         f"{config['task']}")  # fmt: skip
    return suite


def train_condition(config: dict[str, Any], name: str, runs: Path) -> dict[int, dict]:
    """PPO on every training seed under one condition: ``{seed: result}``, kept in the
    cache. Training env i of seed s starts at ``env_seed + 1000 s + i``."""
    env_id = newest_ids()[config["task"]]
    condition = config["conditions"][name]
    overrides = {"env_kwargs": {"randomize": condition["randomize"]}} if condition else None
    out: dict[int, dict] = {}
    for seed in config["training_seeds"]:
        folder = runs / f"ppo_{name}_s{seed}"
        out[seed] = train_kept(env_id, folder, config["timesteps"], seed, overrides,
                               env_seed=config["env_seed"] + 1000 * seed)  # fmt: skip
    return out


def model_label(name: str, seed: int) -> str:
    """The harness's name of a condition's model (``ppo:<its run folder>``)."""
    return f"ppo:ppo_{name}_s{seed}"


def condition_scores(episodes: list, policies: list[str], low: float,
                     top: float) -> np.ndarray:  # fmt: skip
    """Per evaluation seed, the normalised return averaged over ``policies`` (a condition's
    training seeds): 0 is random's mean, 1 the clairvoyant mpc's."""
    scale = top - low if top != low else float("nan")
    by_seed: dict[int, list[float]] = {}
    for e in episodes:
        if e.policy in policies:
            by_seed.setdefault(e.seed, []).append((e.episode_return - low) / scale)
    return np.array([np.mean(by_seed[s]) for s in sorted(by_seed)])


def split_numbers(folder: Path, config: dict[str, Any]) -> dict[str, Any]:
    """A split's numbers from its episodes: each condition's mean score (over seeds and
    evaluation episodes) with the per-training-seed means, the paired difference of the
    conditions with its 95 % interval, and the best schedule's score."""
    episodes = harness.read_episodes(folder / "episodes.csv")
    returns: dict[str, list[float]] = {}
    for e in episodes:
        returns.setdefault(e.policy, []).append(e.episode_return)
    means = {policy: float(np.mean(values)) for policy, values in returns.items()}
    low = means["random"]
    top = next(v for k, v in means.items() if k.startswith("mpc:clairvoyant"))
    scale = top - low if top != low else float("nan")
    out: dict[str, Any] = {"conditions": {}}
    per_seed = {}
    for name in config["conditions"]:
        labels = [model_label(name, s) for s in config["training_seeds"]]
        per_seed[name] = condition_scores(episodes, labels, low, top)
        out["conditions"][name] = {
            "score": float(per_seed[name].mean()),
            "by_training_seed": [(means[p] - low) / scale for p in labels],
        }
    first, second = list(config["conditions"])
    out["difference"] = harness.ci95(list(per_seed[second] - per_seed[first]))
    # the same difference paired by training seed (both conditions train on the same seeds),
    # its interval over the training seeds: the spread between trainings counts here
    by_seed = [b - a for a, b in zip(out["conditions"][first]["by_training_seed"],
                                     out["conditions"][second]["by_training_seed"],
                                     strict=True)]  # fmt: skip
    out["seed_difference"] = harness.ci95(by_seed)
    schedules = {k: v for k, v in means.items()
                 if not k.startswith(("ppo:", "mpc:")) and k != "random"}  # fmt: skip
    best = max(schedules, key=schedules.get) if schedules else None
    out["best_schedule"] = (best, (schedules[best] - low) / scale) if best else ("—", np.nan)
    return out


def verdict(difference: tuple[float, float]) -> str:
    """What a difference (second condition minus first) with its interval shows."""
    mean, half = difference
    if mean - half > 0:
        return "helped"
    if mean + half < 0:
        return "hurt"
    return "no difference beyond the interval"


def suite_section(suite: Suite, numbers: dict[str, dict[str, Any]],
                  config: dict[str, Any]) -> tuple[list[str], list[str]]:  # fmt: skip
    """A suite's table and its findings (one line per test split)."""
    first, second = list(config["conditions"])
    inside = suite.validation.name
    header = ["split", "role", f"{first}", f"{first}: per training seed", f"{second}",
              f"{second}: per training seed", f"{second} − {first}: over training seeds",
              "shows", "over evaluation seeds", "best schedule"]  # fmt: skip
    lines = [
        f"### Suite `{suite.name}`: {suite.description}",
        "",
        "| " + " | ".join(header) + " |",
        "| " + " | ".join("---" for _ in header) + " |",
    ]
    for split in suite.splits:
        n = numbers[split.name]
        cells = []
        for name in (first, second):
            c = n["conditions"][name]
            cells += [f"{c['score']:.2f}", ", ".join(f"{v:.2f}" for v in c["by_training_seed"])]
        mean, half = n["difference"]
        seed_mean, seed_half = n["seed_difference"]
        best, best_score = n["best_schedule"]
        lines.append("| " + " | ".join([f"`{split.name}`", split.role, *cells,
                                         f"{seed_mean:+.2f} ± {seed_half:.2f}",
                                         verdict(n["seed_difference"]),
                                         f"{mean:+.2f} ± {half:.2f}: {verdict(n['difference'])}",
                                         f"`{best}` {best_score:.2f}"]) + " |")  # fmt: skip
    gaps = ["", "| generalisation gap (validation − test) | " + " | ".join(
        f"`{t.name}`" for t in suite.tests) + " |",
        "| --- | " + " | ".join("---:" for _ in suite.tests) + " |"]  # fmt: skip
    for name in (first, second):
        row = [numbers[inside]["conditions"][name]["score"]
               - numbers[t.name]["conditions"][name]["score"] for t in suite.tests]  # fmt: skip
        gaps.append(f"| {name} | " + " | ".join(f"{g:+.2f}" for g in row) + " |")
    findings = []
    for split in suite.tests:
        n = numbers[split.name]
        mean, half = n["seed_difference"]
        e_mean, e_half = n["difference"]
        a = n["conditions"][first]["score"]
        b = n["conditions"][second]["score"]
        spread = max(max(c["by_training_seed"]) - min(c["by_training_seed"])
                     for c in n["conditions"].values())  # fmt: skip
        more = " (more than the difference)" if spread > abs(mean) else ""
        findings.append(f"- `{suite.name}` / `{split.name}`: randomisation: "
                        f"{verdict(n['seed_difference'])} ({first} {a:.2f}, {second} {b:.2f}; "
                        f"difference {mean:+.2f} ± {half:.2f} over the training seeds; "
                        f"{e_mean:+.2f} ± {e_half:.2f} over the evaluation seeds: "
                        f"{verdict(n['difference'])}; one condition's training seeds "
                        f"spread by up to {spread:.2f}{more}).")  # fmt: skip
    return lines + gaps, findings


def run(config: dict[str, Any], runs: Path, on: Backend) -> tuple[str, float]:
    """Train both conditions, score every split of every suite; the section's text and the
    wall time in minutes."""
    started = time.perf_counter()
    env_id = newest_ids()[config["task"]]
    evaluation = config["evaluation"]
    trained = {name: train_condition(config, name, runs) for name in config["conditions"]}
    train_s = time.perf_counter() - started
    schedules = evaluation["schedules"]
    schedules = available_schedules(env_id) if schedules == "all" else list(schedules)
    if "random" not in schedules:
        schedules = ["random", *schedules]
    models = [str(runs / f"ppo_{name}_s{seed}") for name in config["conditions"]
              for seed in config["training_seeds"]]  # fmt: skip
    oracle = f"mpc:clairvoyant:{evaluation['mpc_k']}:{evaluation['mpc_h']}"
    policies = [*schedules, *models, oracle]
    tables, findings = [], []
    for name in config["suites"]:
        suite = suite_of(config, name)
        out = runs / "suites" / suite.name
        run_suite(suite, policies, evaluation["seeds"], evaluation["max_cycles"], out, on,
                  run_benchmark)  # fmt: skip
        numbers = {split.name: split_numbers(out / split.name, config) for split in suite.splits}
        table, found = suite_section(suite, numbers, config)
        tables += [*table, ""]
        findings += found
    minutes = (time.perf_counter() - started) / 60
    first, second = list(config["conditions"])
    randomize = config["conditions"][second].get("randomize")
    steps = next(iter(trained[first].values()))["timesteps"]
    helped = [f for f in findings if "randomisation: helped" in f]
    not_helped = [f for f in findings if "randomisation: helped" not in f]
    summary = (
        f"Randomisation helped on {len(helped)} of the {len(findings)} test splits"
        + (f" and did not help on {len(not_helped)}" if not_helped else "")
        + "."
    )
    text = "\n".join(
        [
            GENERALISATION,  # the section's heading: make baselines keeps it and what follows
            "",
            f"Written by `make generalisation` (`python -m seg_env.agents.generalisation`, "
            f"configs/agents/generalisation.yaml) in **{minutes:.0f} minutes** on this "
            f"{os.cpu_count()}-core machine (training {train_s / 60:.0f} min). {env_id}: PPO "
            "with the zoo config, "
            f"{steps:,} timesteps, training seeds {config['training_seeds']}, under two "
            f"conditions that differ only in the rules their episodes draw: `{first}` (the "
            f"scenario's rules) and `{second}` (randomize {randomize}). Both use the same env "
            f"seeds: training env i of training seed s starts at {config['env_seed']} + 1000 s "
            "+ i. "
            f"Each split: its first {evaluation['seeds']} seeds, {evaluation['max_cycles']} "
            f"cycles; scores are normalised on the split from `random`'s mean return (0) to "
            f"the clairvoyant mpc's (`{oracle}`, 1). A condition's score is the mean over its "
            f"{len(config['training_seeds'])} models and the split's episodes. The difference "
            f"{second} − {first} is taken twice: paired by training seed (both conditions "
            "train with the same seeds), with its 95 % interval (Student t) over the training "
            "seeds, which counts the spread between trainings, and decides what a row shows; "
            "and paired by evaluation seed (each seed's score averaged over the training seeds),"
            " with its interval over the evaluation seeds, which does not. A `train` row scores "
            "a suite's train split as any other: the conditions train on their own rules and "
            "the env seeds above, not on it. A gap is the "
            "validation split's score minus a test split's. Each split's full benchmark "
            f"(every policy, median, IQM, plots) is in `{shown(runs / 'suites')}/`.",
            "",
            *tables,
            "What the numbers show:",
            "",
            *findings,
            "",
            summary,
            "",
        ]
    )
    return text, minutes


def shown(path: Path) -> str:
    """``path`` relative to the repository when it lies in it."""
    return str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path)


def write_section(doc: Path, text: str) -> None:
    """Replace the generalisation section of ``doc`` (from its heading, ``GENERALISATION``, on)
    with ``text``, or append it."""
    head, _ = split_at_generalisation(doc.read_text() if doc.is_file() else "")
    head = head.rstrip("\n")
    doc.write_text((head + "\n\n" if head else "") + text)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--config", default=None, help="a run file (default: the bundled "
                        "configs/agents/generalisation.yaml)")  # fmt: skip
    parser.add_argument("--runs", default=str(ROOT / "runs" / "generalisation"),
                        help="where the models and the splits' benchmarks go")  # fmt: skip
    parser.add_argument("--doc", default=str(DOC), help="the file whose section is written")
    parser.add_argument("--threads", type=int, default=2, help="numba threads per task")
    parser.add_argument("--fresh", action="store_true", help="train and evaluate everything "
                        "again instead of taking finished runs from the cache")  # fmt: skip
    args = parser.parse_args(argv)
    config = load_config(args.config if args.config else CONFIG)
    check_training_seeds(config, [suite_of(config, name) for name in config["suites"]])
    runs = Path(args.runs).resolve()
    with cache.resumable(fresh=args.fresh, folder=runs.parent / "cache"):
        text, minutes = run(config, runs, Backend("local", threads=args.threads))
    write_section(Path(args.doc), text)
    print(text)
    print(f"wrote the generalisation section of {args.doc} in {minutes:.1f} min")


if __name__ == "__main__":
    main()
