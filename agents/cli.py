"""`seg-env train`, `seg-env evaluate` and `seg-env benchmark` (called from seg_env.cli)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import yaml

from agents import harness
from agents.schedules import SCHEDULES, make_schedule
from seg_env import ENV_IDS
from seg_env.env import VibratoryBedEnv


def task_of(env_id: str) -> str:
    if env_id not in ENV_IDS:
        raise ValueError(f"--env: got {env_id!r}, expected one of {list(ENV_IDS)}")
    return "mixing" if "Mixing" in env_id else "separation"


def resolve_policy(spec: str, env_id: str) -> tuple[Any, str, dict]:
    """A schedule name or a trained model (its ``model.zip`` or run folder) -> (policy, name,
    env kwargs the policy needs)."""
    if spec in SCHEDULES:
        probe = VibratoryBedEnv(task=task_of(env_id))
        return make_schedule(spec, probe), spec, {}
    path = Path(spec)
    folder = path if path.is_dir() else path.parent
    if not (folder / "model.zip").exists() and not path.is_file():
        raise ValueError(
            f"policy: got {spec!r}, expected a schedule ({', '.join(SCHEDULES)}) or a trained "
            "model (a run folder or model.zip)"
        )
    from agents.ppo import load_model

    config = folder / "config.yml"
    env_kwargs = yaml.safe_load(config.read_text()).get("env_kwargs", {}) if config.exists() else {}
    return load_model(path), f"ppo:{folder.name}", dict(env_kwargs)


def parse_seeds(text: str | None, episodes: int) -> list[int]:
    """``None`` -> the fixed evaluation set; ``"a-b"`` -> a..b; ``"1,5,9"`` -> those seeds."""
    if text is None:
        return harness.evaluation_seeds(episodes)
    try:
        if "-" in text:
            lo, hi = (int(v) for v in text.split("-", 1))
            return list(range(lo, hi + 1))
        return [int(v) for v in text.split(",")]
    except ValueError:
        raise ValueError(f"--seeds: got {text!r}, expected 'a-b' or a comma list") from None


def run_benchmark(env_id: str, policies: list[str], seeds: list[int], max_cycles: int,
                  out: Path) -> tuple[list[dict], list[Path]]:  # fmt: skip
    task = task_of(env_id)
    episodes, rows = [], []
    for spec in policies:
        policy, name, env_kwargs = resolve_policy(spec, env_id)
        result = harness.run_policy(policy, name, {"task": task, **env_kwargs}, seeds,
                                    max_cycles)  # fmt: skip
        episodes += result
        rows.append(harness.summarise(result, max_cycles))
    rows.sort(key=lambda r: -r["_return"])
    title = (
        f"{env_id}: {len(seeds)} evaluation seeds ({seeds[0]}..{seeds[-1]}), {max_cycles} cycles"
    )
    return rows, harness.write_results(episodes, rows, out, title)


def cmd_benchmark(args: argparse.Namespace) -> int:
    policies = args.policies or list(SCHEDULES)
    seeds = harness.evaluation_seeds(args.seeds)
    out = Path(args.out or Path("runs") / "benchmark" / args.env.split("/")[-1])
    rows, written = run_benchmark(args.env, policies, seeds, args.max_cycles, out)
    print(harness.markdown_table(rows))
    print(f"wrote {', '.join(str(p) for p in written)}")
    return 0


def cmd_evaluate(args: argparse.Namespace) -> int:
    seeds = parse_seeds(args.seeds, args.episodes)
    policy, name, env_kwargs = resolve_policy(args.policy, args.env)
    episodes = harness.run_policy(policy, name, {"task": task_of(args.env), **env_kwargs},
                                  seeds, args.max_cycles)  # fmt: skip
    row = harness.summarise(episodes, args.max_cycles)
    print(harness.markdown_table([row]))
    out = Path(args.out or Path("runs") / "evaluate" / name.replace(":", "_"))
    out.mkdir(parents=True, exist_ok=True)
    stats = [{k: v for k, v in vars(e).items() if k != "s_trace"} for e in episodes]
    (out / "episodes.json").write_text(json.dumps({"env": args.env, "policy": name,
                                                   "episodes": stats}, indent=1))  # fmt: skip
    print(f"wrote {out / 'episodes.json'}")
    return 0


def cmd_train(args: argparse.Namespace) -> int:
    from agents import ppo

    if args.algo != "ppo":
        raise ValueError(f"--algo: got {args.algo!r}, expected 'ppo'")
    task_of(args.env)
    name = f"ppo_{args.env.split('/')[-1]}_s{args.seed}"
    out = Path(args.out or Path("runs") / name)
    result = ppo.train(args.env, out, timesteps=args.timesteps, seed=args.seed,
                       config=args.config or ppo.CONFIG, progress=True)  # fmt: skip
    rate = result["timesteps"] / result["seconds"]
    print(f"trained {result['timesteps']} timesteps in {result['seconds']:.1f} s "
          f"({rate:.0f}/s); saved to {out}/model.zip with config.yml")  # fmt: skip
    return 0


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Add train / evaluate / benchmark to the ``seg-env`` parser."""
    env_help = f"env id, one of {list(ENV_IDS)}"
    train = sub.add_parser("train", help="train a PPO baseline on the batched VectorEnv")
    train.add_argument("--algo", default="ppo")
    train.add_argument("--env", default=ENV_IDS[0], help=env_help)
    train.add_argument("--config", help="zoo-style hyperparameter file (configs/agents/ppo.yml)")
    train.add_argument("--timesteps", type=int, help="total timesteps (default: the config's)")
    train.add_argument("--seed", type=int, default=0)
    train.add_argument("--out", help="output folder (default runs/ppo_<env>_s<seed>)")
    train.set_defaults(run=cmd_train)
    evaluate = sub.add_parser("evaluate", help="episode statistics of a model or a schedule")
    evaluate.add_argument("policy", help="a schedule name or a trained model / run folder")
    evaluate.add_argument("--env", default=ENV_IDS[0], help=env_help)
    evaluate.add_argument("--episodes", type=int, default=8)
    evaluate.add_argument("--seeds", help="seed set: 'a-b' or '1,2,3' (default: evaluation set)")
    evaluate.add_argument("--max-cycles", type=int, default=200)
    evaluate.add_argument("--out")
    evaluate.set_defaults(run=cmd_evaluate)
    bench = sub.add_parser("benchmark", help="compare policies on the fixed evaluation seeds")
    bench.add_argument("--env", default=ENV_IDS[0], help=env_help)
    bench.add_argument("--policies", nargs="*", help="schedules and/or models (default: all "
                       "schedules)")  # fmt: skip
    bench.add_argument("--seeds", type=int, default=8, help="size of the evaluation seed set")
    bench.add_argument("--max-cycles", type=int, default=200)
    bench.add_argument("--out")
    bench.set_defaults(run=cmd_benchmark)
