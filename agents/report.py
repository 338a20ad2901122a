"""`make baselines`: the benchmark protocol, written to docs/benchmarks.md.

For the newest registered id of each task:

1. PPO with the zoo config (`configs/agents/ppo.yml`, the file rl_zoo3 reads) on 3 training
   seeds (0, 1, 2), into runs/ppo_<env>_s<seed>/; the models are copied into
   `agents/models/` (the shipped baselines, with the return they replay to);
2. the PPO levers, each one change to the config, on training seed 0: the discrete action
   head, 3x the timesteps, an entropy bonus, the `surface` observation;
3. every schedule (the tuned ones included), every PPO model, and the mpc oracle in both
   stream modes, on the same evaluation seeds (10000.., disjoint from every training and
   tuning seed), as benchmark tasks of 8 seeds;
4. the table (mean ± 95 % CI, median, IQM, optimality gap against the clairvoyant mpc), the
   spread over the training seeds, the levers, the verdict, the plots, and the wall time.
"""

from __future__ import annotations

import argparse
import inspect
import re
import shutil
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from seg_env import cache
from seg_env.agents import harness, ppo
from seg_env.agents.cli import run_benchmark
from seg_env.agents.ppo import MODELS
from seg_env.agents.schedules import SCHEDULES, available_schedules
from seg_env.backend import Backend
from seg_env.envs.registry import newest_ids, task_of
from seg_env.envs.task import describe_reward, task_params

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "benchmarks.md"
#: The first line of the section that `make generalisation` writes (agents/generalisation.py);
#: this run keeps it, and everything after it, when it rewrites the file.
GENERALISATION = "## Generalisation"
TRAINING_SEEDS = (0, 1, 2)
#: Each lever is one change to the zoo config, trained on seed 0.
LEVERS: dict[str, dict[str, Any]] = {
    "discrete": {"env_kwargs": {"action": "discrete"}},
    "longer": {"n_timesteps": "3x"},
    "entropy": {"ent_coef": 0.01},
    "surface": {"env_kwargs": {"obs": "surface"}},
}
LEVER_TEXT = {
    "discrete": "the discrete action head (`action: discrete`, whole rows per zone)",
    "longer": "3× the timesteps",
    "entropy": "an entropy bonus, `ent_coef: 0.01`",
    "surface": "the `surface` observation (the height profile and its top species)",
}
MPC_K, MPC_H = 32, 10
REPLAY_SEEDS = (10_000, 10_001, 10_002, 10_003)  # the shipped models' recorded returns


def short(env_id: str) -> str:
    return env_id.split("/")[-1]


def model_name(env_id: str, seed: int) -> str:
    """The shipped model's name, as `seg-env evaluate NAME` takes it."""
    return f"ppo-{task_of(env_id)}-s{seed}"


def returns_of(episodes: list, policy: str) -> list[float]:
    return [e.episode_return for e in episodes if e.policy == policy]


def train_kept(env_id: str, out: Path, timesteps: int | None, seed: int,
               overrides: dict | None = None, env_seed: int | None = None) -> dict:  # fmt: skip
    """:func:`ppo.train` into ``out``, kept in the cache of the enclosing
    :func:`seg_env.cache.resumable`: a restarted ``make baselines`` writes a finished
    training's files back instead of training again."""

    def thunk() -> dict:
        result = ppo.train(env_id, out, timesteps=timesteps, seed=seed, progress=False,
                           overrides=overrides, env_seed=env_seed)  # fmt: skip
        files = {p.name: p.read_bytes() for p in sorted(out.iterdir()) if p.is_file()}
        return {"result": result, "files": files}

    where = str(out.relative_to(ROOT)) if out.is_relative_to(ROOT) else str(out)
    key = (env_id, where, timesteps, seed, overrides, env_seed)
    kept = cache.cached_call(cache.current(), ppo.train, key, thunk)
    out.mkdir(parents=True, exist_ok=True)
    for name, data in kept["files"].items():
        if not (out / name).is_file() or (out / name).read_bytes() != data:
            (out / name).write_bytes(data)
    return kept["result"]


def train_all(env_id: str, timesteps: int | None) -> tuple[dict[int, dict], dict[str, dict]]:
    """The 3 training seeds and the levers; ``{seed: result}``, ``{lever: result}``."""
    base = int(timesteps or ppo.load_hyperparams(env_id).get("n_timesteps", 1e5))
    seeds = {}
    for seed in TRAINING_SEEDS:
        out = ROOT / "runs" / f"ppo_{short(env_id)}_s{seed}"
        seeds[seed] = train_kept(env_id, out, base, seed)
    levers = {}
    for lever, change in LEVERS.items():
        change = dict(change)
        steps = base * 3 if change.pop("n_timesteps", None) == "3x" else base
        out = ROOT / "runs" / f"ppo_{short(env_id)}_{lever}_s0"
        levers[lever] = train_kept(env_id, out, steps, 0, change)
    return seeds, levers


def ship_one(run: Path, name: str, env_id: str, max_cycles: int) -> str:
    """Copy a run's model into agents/models/<name>/ with its config and the returns it
    replays to on REPLAY_SEEDS (the replay test checks them)."""
    from seg_env.agents.cli import policy_task

    folder = MODELS / name
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(run / "model.zip", folder / "model.zip")
    shutil.copy(run / "config.yml", folder / "config.yml")
    episodes = policy_task(str(folder), env_id, list(REPLAY_SEEDS), max_cycles)
    record = {"env": env_id, "seeds": list(REPLAY_SEEDS), "max_cycles": max_cycles,
              "returns": [round(e.episode_return, 6) for e in episodes]}  # fmt: skip
    (folder / "record.yml").write_text(
        "# Written by `make baselines`: the returns this model replays to. Re-record (run "
        "make baselines)\n# whenever the dynamics change.\n" + yaml.safe_dump(record)
    )
    return name


def ship(env_id: str, max_cycles: int) -> list[str]:
    """The training seeds' models, shipped (:func:`ship_one`)."""
    return [ship_one(ROOT / "runs" / f"ppo_{short(env_id)}_s{seed}", model_name(env_id, seed),
                     env_id, max_cycles) for seed in TRAINING_SEEDS]  # fmt: skip


def bank_size() -> int:
    """The native vector env's default number of settled start beds."""
    from seg_env.envs.vector import VibratoryBedVectorEnv

    return int(inspect.signature(VibratoryBedVectorEnv).parameters["bank_size"].default)


def start_beds(seeds: list[int], size: int | None = None) -> int:
    """How many of the env's bank of settled start beds (``size``, default
    :func:`bank_size`) ``seeds``' resets pick."""
    from gymnasium.utils import seeding

    from seg_env.envs.beds import draw_start

    size = bank_size() if size is None else size
    return len({draw_start(seeding.np_random(s)[0], size)[0] for s in seeds})


def section(env_id: str, seeds: list[int], max_cycles: int, on: Backend,
            timesteps: int | None) -> tuple[str, bool, str]:  # fmt: skip
    """One task's section of the report, and whether PPO beat the best schedule."""
    name = short(env_id)
    started = time.perf_counter()
    trained, levers = train_all(env_id, timesteps)
    train_s = time.perf_counter() - started
    shipped = ship(env_id, max_cycles)
    ppo_runs = [str(MODELS / n) for n in shipped]
    lever_runs = [str(ROOT / "runs" / f"ppo_{name}_{lever}_s0") for lever in LEVERS]
    oracle = f"mpc:clairvoyant:{MPC_K}:{MPC_H}"
    policies = [*available_schedules(env_id), *ppo_runs, *lever_runs, oracle,
                f"mpc:fresh:{MPC_K}:{MPC_H}"]  # fmt: skip
    bench = ROOT / "runs" / "benchmark" / name
    started = time.perf_counter()
    rows, _ = run_benchmark(env_id, policies, seeds, max_cycles, bench, on)
    bench_s = time.perf_counter() - started
    episodes = harness.read_episodes(bench / "episodes.csv")
    images = DOC.parent / "images"
    images.mkdir(parents=True, exist_ok=True)
    for plot in (
        "s_vs_cycle.png",
        "returns.png",
        "returns_distribution.png",
        "return_vs_energy.png",
        "lift_profiles.png",
    ):
        shutil.copy(bench / plot, images / f"{name}_{plot}")
    by_name = {r["policy"]: r for r in rows}
    ppo_names = [f"ppo:{n}" for n in shipped]
    lever_names = {lever: f"ppo:ppo_{name}_{lever}_s0" for lever in LEVERS}
    # PPO over the training seeds
    seed_means = [float(np.mean(returns_of(episodes, p))) for p in ppo_names]
    pooled = [r for p in ppo_names for r in returns_of(episodes, p)]
    pooled_mean, pooled_half = harness.ci95(pooled)
    spread = float(np.std(seed_means, ddof=1))
    ppo_lines = ["| training seed | shipped as | return (mean ± 95 % CI) | IQM | gap |",
                 "| ---: | --- | --- | ---: | ---: |"]  # fmt: skip
    for seed, p, n in zip(TRAINING_SEEDS, ppo_names, shipped, strict=True):
        r = by_name[p]
        ppo_lines.append(f"| {seed} | `{n}` | {r['return']} | {r['IQM']} | {r.get('gap', '—')} |")
    ppo_lines.append(f"| all 3 | — | {pooled_mean:.2f} ± {pooled_half:.2f} "
                     f"({len(pooled)} episodes) | {harness.iqm(pooled):.2f} | — |")  # fmt: skip
    # the levers against the default config on the same seed
    default = by_name[ppo_names[0]]
    lever_lines = ["| lever (training seed 0) | timesteps | training (s) | return | IQM "
                   "| against the default config (seed 0) |",
                   "| --- | ---: | ---: | --- | ---: | --- |",
                   f"| none: the zoo config | {trained[0]['timesteps']:,} | "
                   f"{trained[0]['seconds']:.0f} | {default['return']} | {default['IQM']} "
                   "| — |"]  # fmt: skip
    for lever, result in levers.items():
        r = by_name[lever_names[lever]]
        against = compare(returns_of(episodes, lever_names[lever]),
                          returns_of(episodes, ppo_names[0]))  # fmt: skip
        lever_lines.append(
            f"| {LEVER_TEXT[lever]} | {result['timesteps']:,} | {result['seconds']:.0f} | "
            f"{r['return']} | {r['IQM']} | {against} |"
        )
    # the verdict: the best PPO (any seed or lever) against the best fixed schedule
    schedules = [r for r in rows if r["policy"] in available_schedules(env_id)]
    best_schedule = max(schedules, key=lambda r: r["_return"])
    candidates = [*ppo_names, *lever_names.values()]
    best_ppo = max((by_name[p] for p in candidates), key=lambda r: r["_return"])
    b_mean, b_half = harness.ci95(returns_of(episodes, best_schedule["policy"]))
    p_mean, p_half = harness.ci95(returns_of(episodes, best_ppo["policy"]))
    beats = p_mean - p_half > b_mean + b_half
    lever = next((k for k, v in lever_names.items() if v == best_ppo["policy"]), None)
    if lever is not None:  # ship the winning lever's model too, so the row runs by name
        run = ROOT / "runs" / f"ppo_{name}_{lever}_s0"
        shipped_best = ship_one(run, f"ppo-{task_of(env_id)}-{lever}-s0", env_id, max_cycles)
    else:
        shipped_best = best_ppo["policy"].removeprefix("ppo:")
    posthoc = (f" The best PPO run is chosen on these evaluation seeds among the 3 training "
               f"seeds and the 4 levers (a lever has one training seed): a choice made after "
               "the fact, so the margin is optimistic. It is shipped as "
               f"`{shipped_best}`.")  # fmt: skip
    if beats:
        verdict = (f"**PPO beats the best fixed schedule** by more than the CIs: "
                   f"`{best_ppo['policy']}` {best_ppo['return']} against "
                   f"`{best_schedule['policy']}` {best_schedule['return']}." + posthoc)  # fmt: skip
    else:
        verdict = (f"**PPO does not beat the best fixed schedule by more than the CIs**: its "
                   f"best, `{best_ppo['policy']}`, {best_ppo['return']} against "
                   f"`{best_schedule['policy']}` {best_schedule['return']}." + posthoc)  # fmt: skip
    low = by_name["random"]["_return"]
    top = next(r for r in rows if r["policy"].startswith(harness.ORACLE))
    fresh = next(r for r in rows if r["policy"].startswith("mpc:fresh"))
    gap_text = (f"The gap scale: `random` {low:.2f} is 0, the clairvoyant mpc "
                f"{top['_return']:.2f} is 1; the honest (fresh-stream) mpc reaches "
                f"{fresh.get('gap', '—')}, the best schedule {best_schedule.get('gap', '—')} "
                f"and the best PPO {best_ppo.get('gap', '—')}.")  # fmt: skip
    text = (
        f"## {env_id}\n\n"
        f"Reward: {describe_reward(task_params(task_of(env_id)))} (`seg_env/task.py`).\n\n"
        f"Evaluation: {len(seeds)} seeds {seeds[0]}..{seeds[-1]} (seed numbers disjoint from "
        "the training envs' (0..) and the sweep's tuning seeds (20000..); a reset takes its "
        f"start bed from the env's bank of {bank_size()} settled beds and its random stream "
        f"from the seed, so these episodes start from {start_beds(seeds)} of the {bank_size()} "
        "beds that training "
        "starts from too, with streams of their own), "
        f"{max_cycles} cycles, one episode each, as benchmark tasks of 8 seeds. Return: mean "
        "± 95 % CI (Student t), the median and the interquartile mean (IQM) over the seeds; "
        "gap: (return − random) / (clairvoyant mpc − random) of the means (above 1: better "
        "than the oracle, shown as it is). T_all: the median over seeds of the first cycle "
        "with every intruder at the surface, censored runs counted as later than every other "
        f"(`> {max_cycles}` when the median falls among them). mpc: K = {MPC_K} candidates, "
        f"H = {MPC_H} cycles (agents/mpc.py). Training took {train_s / 60:.1f} min, the "
        f"benchmark {bench_s / 60:.1f} min.\n\n"
        f"{harness.markdown_table(rows)}\n\n"
        f"{gap_text}\n\n"
        f"PPO over its {len(TRAINING_SEEDS)} training seeds (the zoo config): the spread of "
        f"the per-seed means is {spread:.2f} (standard deviation; means "
        f"{', '.join(f'{m:.2f}' for m in seed_means)}).\n\n" + "\n".join(ppo_lines) + "\n\n"
        "The PPO levers, one change each to the config:\n\n" + "\n".join(lever_lines) + "\n\n"
        f"{verdict}\n\n"
        f"![returns per seed](images/{name}_returns_distribution.png)\n"
        f"![S against cycle](images/{name}_s_vs_cycle.png)\n"
        f"![returns](images/{name}_returns.png)\n"
        f"![return against energy](images/{name}_return_vs_energy.png)\n\n"
        f"Each policy's lift per column against the cycle, on evaluation seed {seeds[0]}:\n\n"
        f"![lift profiles](images/{name}_lift_profiles.png)\n"
    )
    why = (f"- **{env_id}**: the best schedule `{best_schedule['policy']}` reaches a gap of "
           f"{best_schedule.get('gap', '—')} and the best PPO `{best_ppo['policy']}` "
           f"{best_ppo.get('gap', '—')}, against the honest mpc's {fresh.get('gap', '—')} "
           f"and the oracle's 1. The 95 % CIs of the two are ±{b_half:.2f} and "
           f"±{p_half:.2f} around means {b_mean:.2f} and {p_mean:.2f}: to win by more than "
           f"the CIs PPO needs {b_mean + b_half + p_half:.2f}. Across training seeds its "
           f"means spread by {spread:.2f}; the levers' paired differences from the default "
           "config are in the levers table.")  # fmt: skip
    return text, beats, why


def kept_generalisation(text: str, doc: Path) -> str:
    """``text`` with the generalisation section of ``doc`` (from :data:`GENERALISATION` on,
    written by `make generalisation`) after it, when ``doc`` has one."""
    _, section = split_at_generalisation(doc.read_text() if doc.is_file() else "")
    return text.rstrip("\n") + "\n\n" + section if section else text


def split_at_generalisation(text: str) -> tuple[str, str]:
    """``text`` cut before its line :data:`GENERALISATION` (the heading alone on its line):
    what comes before, and the section from the heading on (empty when there is none)."""
    match = re.search(rf"^{re.escape(GENERALISATION)}$", text, flags=re.M)
    return (text, "") if match is None else (text[: match.start()], text[match.start() :])


def compare(these: list[float], those: list[float]) -> str:
    """``a − b`` of the means with its 95 % CI half-width (paired by seed)."""
    diff = np.asarray(these) - np.asarray(those)
    mean, half = harness.ci95(list(diff))
    sign = "better" if mean - half > 0 else "worse" if mean + half < 0 else "within the CI"
    return f"{mean:+.2f} ± {half:.2f} ({sign})"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--timesteps", type=int, help="PPO budget per run (default: config)")
    parser.add_argument("--seeds", type=int, default=32)
    parser.add_argument("--max-cycles", type=int, default=200)
    parser.add_argument("--threads", type=int, default=2, help="numba threads per task")
    parser.add_argument("--fresh", action="store_true",
                        help="train and evaluate everything again instead of taking finished "
                             "runs from runs/cache")  # fmt: skip
    args = parser.parse_args()
    started = time.perf_counter()
    seeds = harness.evaluation_seeds(args.seeds)
    on = Backend("local", threads=args.threads)
    if MODELS.is_dir():  # the shipped set is exactly what this run ships
        shutil.rmtree(MODELS)
    sections, beaten, reasons = [], [], []
    for env_id in newest_ids().values():  # the newest id of each task
        with cache.resumable(fresh=args.fresh, folder=ROOT / "runs" / "cache"):
            text, beats, why = section(env_id, seeds, args.max_cycles, on, args.timesteps)
        sections.append(text)
        beaten.append(beats)
        reasons.append(why)
    minutes = (time.perf_counter() - started) / 60
    why = "" if any(beaten) else WHY + "\n".join(reasons) + "\n"
    header = (
        "# Benchmarks of excitation schedules\n\n"
        "Written by `make baselines` (`python -m seg_env.agents.report`); every number below comes "
        f"from that command, which also copies the plots from `runs/benchmark/` into "
        f"`docs/images/` and the PPO models into `agents/models/`. The whole run took "
        f"**{minutes:.0f} minutes** on this 2-core machine. Schedules: "
        f"{', '.join(f'`{s}`' for s in SCHEDULES)} (configs/agents/schedules.yaml) and the "
        "tuned ones of `seg-env sweep` (configs/agents/tuned_schedules.yaml). The last "
        "section, Generalisation, is `make generalisation`'s (this command keeps it).\n\n"
    )
    DOC.write_text(kept_generalisation(header + "\n".join(sections) + why, DOC))
    print(f"wrote {DOC} in {minutes:.1f} min")


WHY = """
## Why PPO does not beat the best schedule

PPO beat the best fixed schedule by more than the CIs on neither task. The numbers, per task
(gap: 0 is `random`, 1 the clairvoyant mpc):

"""


if __name__ == "__main__":
    main()
