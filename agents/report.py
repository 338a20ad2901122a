"""`make baselines`: train PPO on both tasks and write docs/benchmarks.md from the harness.

For each env: PPO with the zoo config (its `n_timesteps`, seed 0) into runs/ppo_<env>_s0/,
then every fixed schedule and the trained model on the fixed evaluation seeds; the tables and
the comparison of PPO with the best fixed schedule are written from those numbers.
"""

from __future__ import annotations

import argparse
import csv
import shutil
from pathlib import Path

from agents import harness, ppo
from agents.cli import run_benchmark
from agents.schedules import available_schedules
from seg_env import ENV_IDS
from seg_env.task import describe_reward, task_params

DOC = Path(__file__).resolve().parent.parent / "docs" / "benchmarks.md"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--timesteps", type=int, help="PPO budget per task (default: config)")
    parser.add_argument("--seeds", type=int, default=8)
    parser.add_argument("--max-cycles", type=int, default=200)
    parser.add_argument("--out", default=str(DOC))
    args = parser.parse_args()
    seeds = harness.evaluation_seeds(args.seeds)
    sections = []
    for env_id in ENV_IDS:
        name = env_id.split("/")[-1]
        run = Path("runs") / f"ppo_{name}_s0"
        trained = ppo.train(env_id, run, timesteps=args.timesteps, seed=0, progress=False)
        bench = Path("runs") / "benchmark" / name
        policies = [*available_schedules(env_id), str(run)]
        rows, _ = run_benchmark(env_id, policies, seeds, args.max_cycles, bench)
        images = Path(args.out).parent / "images"
        images.mkdir(parents=True, exist_ok=True)
        for plot in ("s_vs_cycle.png", "returns.png"):
            shutil.copy(bench / plot, images / f"{name}_{plot}")
        ppo_row = next(r for r in rows if r["policy"].startswith("ppo:"))
        best = next(r for r in rows if not r["policy"].startswith("ppo:"))
        with open(bench / "episodes.csv") as handle:
            episodes = list(csv.DictReader(handle))
        ppo_mean, ppo_half = harness.ci95([float(e["episode_return"]) for e in episodes
                                           if e["policy"] == ppo_row["policy"]])  # fmt: skip
        best_mean, best_half = harness.ci95([float(e["episode_return"]) for e in episodes
                                             if e["policy"] == best["policy"]])  # fmt: skip
        overlap = abs(ppo_mean - best_mean) <= (ppo_half + best_half)
        if overlap:
            verdict = (f"PPO **matches** the best fixed schedule, `{best['policy']}` (their "
                       "95 % intervals overlap)")  # fmt: skip
        elif ppo_mean > best_mean:
            verdict = f"PPO **beats** the best fixed schedule, `{best['policy']}`"
        else:
            verdict = f"PPO **does not beat** the best fixed schedule, `{best['policy']}`"
        task = "mixing" if "Mixing" in env_id else "separation"
        sections.append(
            f"## {env_id}\n\n"
            f"Reward: {describe_reward(task_params(task))} (`seg_env/task.py`).\n\n"
            f"PPO: {trained['timesteps']:,} timesteps (zoo config `configs/agents/ppo.yml`, "
            f"seed 0, {trained['seconds']:.0f} s of training here). Evaluation: "
            f"{len(seeds)} seeds {seeds[0]}..{seeds[-1]}, {args.max_cycles} cycles, one "
            "episode each; mean ± 95 % CI (Student t); T_all is the median over seeds of the "
            "first cycle with every intruder at the surface, censored runs (never) counted "
            f"as later than every other and shown as `> {args.max_cycles}` when the median "
            "falls among them; energy is the summed mass-weighted mean lift (rows).\n\n"
            f"{harness.markdown_table(rows)}\n\n"
            f"{verdict}: {ppo_row['return']} against {best['return']}.\n\n"
            f"![S against cycle](images/{name}_s_vs_cycle.png)\n"
            f"![returns](images/{name}_returns.png)\n"
        )
    why = (
        "## Why PPO does no better than the best schedule here\n\n"
        "Where PPO does not clearly win above, these are the likely reasons (not yet tested one "
        "by one):\n\n"
        "- **Budget.** The zoo config trains for about 1,000 episodes; the effect of a lift "
        "profile on S builds up over tens of cycles, a long credit-assignment horizon for "
        "that budget.\n"
        "- **Corner solutions.** Fixed schedules command the edges of the action box (full "
        "lift in some zones, none in others). A Gaussian policy whose samples are clipped to "
        "the box reaches such bang-bang actions only with a large, well-placed mean; with "
        "`lin_3e-4` and `ent_coef: 0` it tends to settle on a cautious interior profile "
        "(compare the energy columns).\n"
        "- **Small margins.** Where many schedules end close together (separation: most steady "
        "lifts bring the intruders up within tens of cycles), the policy's exploration noise "
        "costs about as much as it can gain.\n\n"
        "Longer training, a discrete action head (`action: discrete`) or a tuned entropy "
        "bonus are the obvious next experiments.\n"
    )
    lost = any("does not beat" in sec or "matches" in sec for sec in sections)
    text = (
        "# Benchmarks of excitation schedules\n\n"
        "Written by `make baselines` (`python -m agents.report`); every number below comes "
        "from that command, which also copies the plots from `runs/benchmark/` into "
        "`docs/images/`.\n\n" + "\n".join(sections) + ("\n" + why if lost else "")
    )
    Path(args.out).write_text(text)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
