"""`seg-env sweep CONFIG`: search one schedule family's parameters for the best fixed schedule.

The config (YAML, validated: an unknown key is an error that names it) gives the env, the
family (a schedule of :data:`agents.schedules.SCHEDULES`), a range per parameter, the starting
point, the number of trials and two seed sets: the *tuning* seeds that score every trial and
the *re-score* seeds, fresh, on which the best parameters and the starting point are scored
again. Neither may hold an evaluation seed of the benchmark (``harness.EVAL_SEED_BASE`` on).

With ``--backend local`` the search is Optuna's TPE sampler in this process; with ``ray`` it
is Ray Tune with the same sampler (Tune's ``OptunaSearch``), one trial per Ray task. Both
evaluate the starting point first. A trial's score is the mean episode return on the tuning
seeds (one native vector env per chunk of seeds).

Outputs (in ``out``): ``trials.csv`` (every trial), ``summary.md``, ``score.png`` (the score
over the parameters), and the best schedule as an entry of the tuned-schedules file
(the user folder's, :func:`seg_env.agents.schedules.user_tuned_file`) that ``seg-env
evaluate``, ``benchmark`` and ``make
baselines`` read.
"""

from __future__ import annotations

import csv
import itertools
import math
import os
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from seg_env import progress
from seg_env.agents import harness
from seg_env.agents.schedules import SCHEDULES, make_schedule, schedule_params, user_tuned_file
from seg_env.backend import LOCAL, MAX_RETRIES, Backend, chunks, connect, run_tasks
from seg_env.envs.registry import ENV_IDS, env_kwargs_of

KEYS = ("name", "env", "schedule", "params", "start", "trials", "tuning_seeds",
        "rescore_seeds", "max_cycles", "sampler_seed")  # fmt: skip
SEED_KEYS = ("first", "count")
EVAL_SEED_SPAN = 10_000  # the benchmark's evaluation seeds: EVAL_SEED_BASE .. + this
MAX_SEEDS = 10_000  # per seed set
MAX_TRIALS = 10_000


@dataclass(frozen=True)
class SweepConfig:
    """A validated sweep config (see the module docstring)."""

    name: str  # the tuned schedule's name in the tuned-schedules file
    env: str
    schedule: str  # the family
    params: dict[str, tuple[float, float]]
    start: dict[str, float]
    trials: int
    tuning_seeds: tuple[int, ...]
    rescore_seeds: tuple[int, ...]
    max_cycles: int = 200
    sampler_seed: int = 0
    source: str = "<dict>"
    integers: tuple[str, ...] = ()  # the parameters the family takes as whole numbers


def _fail(source: str, key: str, value: Any, expected: str) -> ValueError:
    return ValueError(f"{source}: {key}: got {value!r}, expected {expected}")


def _seeds(source: str, key: str, value: Any) -> tuple[int, ...]:
    if not isinstance(value, dict):
        raise _fail(source, key, value, "a mapping {first, count}")
    for k in value:
        if k not in SEED_KEYS:
            raise _fail(source, f"{key}.{k}", k, f"one of {list(SEED_KEYS)}")
    first, count = value.get("first"), value.get("count")
    for k, v in (("first", first), ("count", count)):
        if not isinstance(v, int) or isinstance(v, bool) or v < (1 if k == "count" else 0):
            raise _fail(source, f"{key}.{k}", v, "a non-negative integer (count: positive)")
    if count > MAX_SEEDS:
        raise _fail(source, f"{key}.count", count, f"at most {MAX_SEEDS}")
    seeds = tuple(range(first, first + count))
    base = harness.EVAL_SEED_BASE
    if any(base <= s < base + EVAL_SEED_SPAN for s in seeds):
        raise _fail(source, key, value, f"seeds outside the evaluation seeds {base}.."
                    f"{base + EVAL_SEED_SPAN - 1}")  # fmt: skip
    return seeds


def load_sweep(config: str | Path | dict) -> SweepConfig:
    """Read and check a sweep config (a path or a mapping)."""
    source = "<dict>"
    if not isinstance(config, dict):
        source = str(config)
        path = Path(config)
        if not path.is_file():
            raise ValueError(f"sweep: got {source!r}, expected a YAML file")
        config = yaml.safe_load(path.read_text()) or {}
        if not isinstance(config, dict):
            raise _fail(source, "sweep", config, "a mapping")
    for key in config:
        if key not in KEYS:
            raise _fail(source, key, key, f"one of {list(KEYS)}")
    for key in ("name", "env", "schedule", "params", "start", "trials", "tuning_seeds",
                "rescore_seeds"):  # fmt: skip
        if key not in config:
            raise _fail(source, key, None, "a value (the key is required)")
    name, env, family = config["name"], config["env"], config["schedule"]
    if not isinstance(name, str) or not name.isidentifier() or name in SCHEDULES:
        raise _fail(source, "name", name, "an identifier that is not a built-in schedule")
    if env not in ENV_IDS:
        raise _fail(source, "env", env, f"one of {list(ENV_IDS)}")
    if family not in SCHEDULES:
        raise _fail(source, "schedule", family, f"one of {list(SCHEDULES)}")
    params: dict[str, tuple[float, float]] = {}
    if not isinstance(config["params"], dict) or not config["params"]:
        raise _fail(source, "params", config["params"], "a mapping of parameter: {low, high}")
    for p, bounds in config["params"].items():
        if not isinstance(bounds, dict) or set(bounds) != {"low", "high"}:
            raise _fail(source, f"params.{p}", bounds, "a mapping {low, high}")
        low, high = bounds["low"], bounds["high"]
        if not all(isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
                   for v in (low, high)):  # fmt: skip
            raise _fail(source, f"params.{p}", bounds, "finite numbers low < high")
        if not low < high:
            raise _fail(source, f"params.{p}", bounds, "low < high")
        params[p] = (float(low), float(high))
    start = config["start"]
    if not isinstance(start, dict) or set(start) != set(params):
        raise _fail(source, "start", start, f"a value for each of {sorted(params)}")
    for p, v in start.items():
        low, high = params[p]
        if not isinstance(v, int | float) or isinstance(v, bool) or not low <= v <= high:
            raise _fail(source, f"start.{p}", v, f"a number in [{low:g}, {high:g}]")
    trials = config["trials"]
    if not isinstance(trials, int) or isinstance(trials, bool) or not 1 <= trials <= MAX_TRIALS:
        raise _fail(source, "trials", trials, f"an integer in 1..{MAX_TRIALS}")
    tuning = _seeds(source, "tuning_seeds", config["tuning_seeds"])
    rescore = _seeds(source, "rescore_seeds", config["rescore_seeds"])
    if set(tuning) & set(rescore):
        raise _fail(source, "rescore_seeds", config["rescore_seeds"],
                    "seeds disjoint from tuning_seeds")  # fmt: skip
    max_cycles = config.get("max_cycles", 200)
    if not isinstance(max_cycles, int) or isinstance(max_cycles, bool) or max_cycles < 1:
        raise _fail(source, "max_cycles", max_cycles, "a positive integer")
    sampler_seed = config.get("sampler_seed", 0)
    if not isinstance(sampler_seed, int) or isinstance(sampler_seed, bool):
        raise _fail(source, "sampler_seed", sampler_seed, "an integer")
    defaults = schedule_params().get(SCHEDULES[family][1], {})
    integers = tuple(p for p in params if isinstance(defaults.get(p), int)
                     and not isinstance(defaults.get(p), bool))  # fmt: skip
    for p in integers:
        low, high = params[p]
        if low != int(low) or high != int(high) or start[p] != int(start[p]):
            raise _fail(source, f"params.{p}", config["params"][p],
                        f"whole numbers: {family}'s {p} is an integer")  # fmt: skip
    cfg = SweepConfig(name, env, family, params, {p: float(v) for p, v in start.items()},
                      trials, tuning, rescore, max_cycles, sampler_seed, source,
                      integers)  # fmt: skip
    # the family must take these parameters, at the start and at every corner of the box
    from seg_env.envs.env import VibratoryBedEnv

    probe = VibratoryBedEnv(**env_kwargs_of(env))
    corners = [dict(zip(params, c, strict=True)) for c in itertools.product(*params.values())]
    for point in [cfg.start, *corners]:
        try:
            schedule = make_schedule(family, probe, **typed(cfg, point))
            for cycle in range(3):
                lifts = np.asarray(schedule.lifts(cycle, np.zeros(probe.observation_space.shape)))
                if lifts.shape != (probe.n_zones,) or not np.all(np.isfinite(lifts)):
                    raise ValueError(f"lifts {lifts!r}")
        except (TypeError, ValueError, ZeroDivisionError) as err:
            raise _fail(source, "params", point, f"parameters {family!r} takes and runs "
                        f"with ({type(err).__name__}: {err})") from None  # fmt: skip
    return cfg


def typed(cfg: SweepConfig, params: dict[str, float]) -> dict[str, float | int]:
    """``params`` with the integer parameters as ints."""
    return {p: int(round(v)) if p in cfg.integers else float(v) for p, v in params.items()}


# ---------------------------------------------------------------- scoring


def schedule_task(env_id: str, family: str, params: dict[str, float], seeds: list[int],
                  max_cycles: int) -> list[float]:  # fmt: skip
    """The episode returns of ``family`` with ``params`` on one chunk of seeds."""
    from seg_env.envs.vector import VibratoryBedVectorEnv

    kwargs = env_kwargs_of(env_id)
    probe = VibratoryBedVectorEnv(num_envs=1, **kwargs)
    policy = make_schedule(family, probe, **params)  # typed by the caller (typed())
    probe.close()
    episodes = harness.run_policy(policy, family, kwargs, seeds, max_cycles)
    return [e.episode_return for e in episodes]


def returns(cfg: SweepConfig, params: dict[str, float], seeds: tuple[int, ...],
            on: Backend = LOCAL) -> list[float]:  # fmt: skip
    """Episode returns of ``params`` on ``seeds``, one task per chunk of seeds."""
    params = typed(cfg, params)
    tasks = [(cfg.env, cfg.schedule, params, chunk, cfg.max_cycles) for chunk in chunks(seeds)]
    return [r for part in run_tasks(schedule_task, tasks, on, desc="score") for r in part]


def score(cfg: SweepConfig, params: dict[str, float]) -> float:
    """A trial's score: the mean return on the tuning seeds (computed where it is called)."""
    return float(np.mean(returns(cfg, params, cfg.tuning_seeds)))


# ---------------------------------------------------------------- the searches


def search_optuna(cfg: SweepConfig, storage: Path | None = None,
                  fresh: bool = False) -> list[tuple[dict[str, float], float]]:  # fmt: skip
    """Optuna's TPE in this process: ``(params, score)`` per trial, in trial order.

    With ``storage`` (a SQLite file) the study is Optuna's stored one: a restarted sweep loads
    it and runs only the trials left (``fresh`` starts again). Each trial's sampler is seeded
    with ``sampler_seed`` plus the number of trials done, so a resumed sweep proposes what an
    uninterrupted one would have.
    """
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    url = None
    if storage is not None:
        storage.parent.mkdir(parents=True, exist_ok=True)
        if fresh:
            storage.unlink(missing_ok=True)
        url = f"sqlite:///{storage}"
    study = optuna.create_study(direction="maximize", storage=url, study_name=cfg.name,
                                load_if_exists=True)  # fmt: skip

    def complete() -> list[Any]:
        return [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]

    if not complete():  # new, or stopped inside the starting point: start again
        if study.trials:
            optuna.delete_study(study_name=cfg.name, storage=url)
            study = optuna.create_study(direction="maximize", storage=url, study_name=cfg.name)
        study.enqueue_trial(cfg.start)

    def objective(trial: Any) -> float:
        params = {}
        for p, (lo, hi) in cfg.params.items():
            if p in cfg.integers:
                params[p] = float(trial.suggest_int(p, int(lo), int(hi)))
            else:
                params[p] = trial.suggest_float(p, lo, hi)
        return score(cfg, params)

    done = len(complete())
    with progress.bar(cfg.trials, f"sweep {cfg.name}", unit="trial", initial=done) as bar:
        while len(complete()) < cfg.trials:
            study.sampler = optuna.samplers.TPESampler(seed=cfg.sampler_seed + len(complete()))
            study.optimize(objective, n_trials=1)
            bar.update()
            bar.set_postfix(best=f"{max(t.value for t in complete()):.3f}")
    return [({p: float(t.params[p]) for p in cfg.params}, float(t.value)) for t in complete()]


def _tune_trial(config: dict[str, Any], cfg: SweepConfig, threads: int) -> None:
    """A Ray Tune trial: the config's parameters scored on the tuning seeds."""
    from ray import tune

    from seg_env.backend import kill_hook, set_threads

    kill_hook()  # test-only: a trial whose worker dies is retried (FailureConfig)
    set_threads(threads)
    tune.report({"score": score(cfg, {p: float(config[p]) for p in cfg.params})})


def search_tune(cfg: SweepConfig, on: Backend) -> list[tuple[dict[str, float], float]]:
    """Ray Tune with Optuna's sampler, the starting point first: ``(params, score)`` per
    trial, in the order the searcher proposed them."""
    import optuna

    os.environ.setdefault("RAY_AIR_NEW_OUTPUT", "0")  # with verbose=0: no trial tables printed
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    connect(on)
    from ray import tune
    from ray.tune.search.optuna import OptunaSearch

    space = {p: tune.randint(int(lo), int(hi) + 1) if p in cfg.integers else tune.uniform(lo, hi)
             for p, (lo, hi) in cfg.params.items()}  # fmt: skip
    searcher = OptunaSearch(metric="score", mode="max", seed=cfg.sampler_seed,
                            points_to_evaluate=[dict(cfg.start)])  # fmt: skip
    with tempfile.TemporaryDirectory(prefix="seg_env_tune_") as storage:
        tuner = tune.Tuner(
            tune.with_resources(
                tune.with_parameters(_tune_trial, cfg=cfg, threads=on.threads), {"cpu": on.threads}
            ),  # fmt: skip
            param_space=space,
            tune_config=tune.TuneConfig(
                search_alg=searcher, num_samples=cfg.trials, metric="score", mode="max"
            ),  # fmt: skip
            run_config=tune.RunConfig(
                storage_path=storage,
                name=cfg.name,
                verbose=0,
                failure_config=tune.FailureConfig(max_failures=MAX_RETRIES),
            ),  # fmt: skip
        )
        grid = tuner.fit()
        found = []
        for result in grid:
            if result.error is not None:
                raise RuntimeError(f"sweep {cfg.name}: a trial failed: {result.error}")
            params = {p: float(result.config[p]) for p in cfg.params}
            trial_id = result.metrics["trial_id"]  # random; the folder numbers the proposal
            number = re.search(rf"_{trial_id}_(\d+)", Path(result.path).name)
            found.append((int(number.group(1)) if number else len(found), params,
                          float(result.metrics["score"])))  # fmt: skip
    found.sort(key=lambda t: t[0])
    return [(params, s) for _, params, s in found]


# ---------------------------------------------------------------- the command


@dataclass(frozen=True)
class SweepResult:
    trials: list[tuple[dict[str, float], float]]
    best: dict[str, float]
    best_tuning: float
    rescore_best: tuple[float, float]  # mean and 95 % CI half-width on the re-score seeds
    rescore_start: tuple[float, float]


def run_sweep(cfg: SweepConfig, out: Path, on: Backend = LOCAL, schedules_file: Path | None = None,
              fresh: bool = False) -> tuple[SweepResult, list[Path]]:  # fmt: skip
    """Search, re-score the best and the start on the fresh seeds, write the outputs and the
    best schedule's entry in ``schedules_file`` (default the user folder's,
    :func:`user_tuned_file`)."""
    schedules_file = Path(schedules_file or user_tuned_file())
    if on.kind == "local":
        trials = search_optuna(cfg, Path(out) / "study.db", fresh)
    else:
        trials = search_tune(cfg, on)
    best, best_score = max(trials, key=lambda t: t[1])
    rescore_best = harness.ci95(returns(cfg, best, cfg.rescore_seeds, on))
    rescore_start = harness.ci95(returns(cfg, cfg.start, cfg.rescore_seeds, on))
    result = SweepResult(trials, best, best_score, rescore_best, rescore_start)
    written = write_outputs(cfg, result, out, on)
    write_entry(cfg, result, schedules_file)
    return result, [*written, schedules_file]


def _ci(m: tuple[float, float]) -> str:
    return f"{m[0]:.2f} ± {m[1]:.2f}" if math.isfinite(m[1]) else f"{m[0]:.2f}"


def write_outputs(cfg: SweepConfig, result: SweepResult, out: Path, on: Backend) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    names = list(cfg.params)
    table = out / "trials.csv"
    with open(table, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["trial", *names, "score"])
        for k, (params, s) in enumerate(result.trials):
            writer.writerow([k, *(f"{params[p]:.6g}" for p in names), f"{s:.6g}"])
    search = "Optuna (TPE), this process" if on.kind == "local" else "Ray Tune (OptunaSearch)"

    def seeds(s: tuple[int, ...]) -> str:
        return f"{len(s)} seeds ({s[0]}..{s[-1]})"

    lines = [f"# Sweep `{cfg.name}`: `{cfg.schedule}` on {cfg.env}", "",
             f"{len(result.trials)} trials by {search}; score: the mean return over the tuning "
             f"{seeds(cfg.tuning_seeds)}, {cfg.max_cycles} cycles. Trial 0 is the starting "
             "point.", "",
             "| | " + " | ".join(names) + " | tuning score | re-scored (fresh "
             f"{seeds(cfg.rescore_seeds)}, mean ± 95 % CI) |",
             "| --- | " + " | ".join("---:" for _ in names) + " | ---: | ---: |",
             f"| start | {' | '.join(f'{cfg.start[p]:.3g}' for p in names)} | "
             f"{result.trials[0][1]:.2f} | {_ci(result.rescore_start)} |",
             f"| best | {' | '.join(f'{result.best[p]:.3g}' for p in names)} | "
             f"{result.best_tuning:.2f} | {_ci(result.rescore_best)} |", "",
             f"Written to the tuned schedules as `{cfg.name}`: "
             + ("the best trial." if kept(result) else "the start, because the best trial "
                "re-scores worse than it on the fresh seeds."), ""]  # fmt: skip
    summary = out / "summary.md"
    summary.write_text("\n".join(lines))
    return [table, summary, plot_scores(cfg, result, out)]


def plot_scores(cfg: SweepConfig, result: SweepResult, out: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(cfg.params)
    scores = np.array([s for _, s in result.trials])
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    if len(names) >= 2:
        x = [p[names[0]] for p, _ in result.trials]
        y = [p[names[1]] for p, _ in result.trials]
        dots = ax.scatter(x, y, c=scores, cmap="viridis", s=40, edgecolors="k", lw=0.4)
        fig.colorbar(dots, ax=ax, label="score (mean tuning return)")
        ax.scatter([cfg.start[names[0]]], [cfg.start[names[1]]], marker="s", s=90,
                   facecolors="none", edgecolors="tab:red", label="start")  # fmt: skip
        ax.scatter([result.best[names[0]]], [result.best[names[1]]], marker="*", s=160,
                   color="tab:red", label="best")  # fmt: skip
        ax.set_xlabel(names[0])
        ax.set_ylabel(names[1])
        ax.legend(fontsize=8)
    else:
        ax.scatter([p[names[0]] for p, _ in result.trials], scores, s=30)
        ax.set_xlabel(names[0])
        ax.set_ylabel("score (mean tuning return)")
    ax.set_title(f"{cfg.name}: {cfg.schedule} on {cfg.env.split('/')[-1]}", fontsize=9)
    fig.tight_layout()
    path = out / "score.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def kept(result: SweepResult) -> bool:
    """Whether the best trial re-scores at least as well as the start on the fresh seeds (if
    not, the entry keeps the start: the search did not generalise)."""
    return result.rescore_best[0] >= result.rescore_start[0]


def write_entry(cfg: SweepConfig, result: SweepResult, path: Path) -> None:
    """Add (or replace) ``cfg.name``'s entry in the tuned-schedules file: the best trial's
    parameters, or the start's when the best re-scores worse than it (:func:`kept`)."""
    data = yaml.safe_load(path.read_text()) if path.exists() else None
    data = data or {}
    best = kept(result)
    data[cfg.name] = {
        "family": cfg.schedule,
        "params": typed(cfg, result.best if best else cfg.start),
        "env": cfg.env,
        "sweep": cfg.source,
        "tuning_score": float(result.best_tuning if best else result.trials[0][1]),
        "rescore": float((result.rescore_best if best else result.rescore_start)[0]),
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    header = ("# Schedules found by `seg-env sweep` (agents/sweep.py): each is a family of "
              "agents/schedules.py\n# with the best parameters of its sweep; `seg-env "
              "evaluate NAME` and `benchmark` take them.\n")  # fmt: skip
    path.write_text(header + yaml.safe_dump(data, sort_keys=True))
