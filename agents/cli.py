"""`seg-env train`, `seg-env evaluate` and `seg-env benchmark` (called from seg_env.cli)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import yaml

from seg_env import backend, cache
from seg_env.agents import harness
from seg_env.agents.mpc import MPC, STREAMS, parse_spec
from seg_env.agents.schedules import available_schedules, make_schedule
from seg_env.backend import LOCAL, Backend, chunks, run_tasks, set_threads
from seg_env.cliargs import add_command, add_long_run, add_seeds, parse_seed_list, positive
from seg_env.envs.env import VibratoryBedEnv
from seg_env.envs.registry import ENV_IDS, env_kwargs_of, newest_ids, task_of


def resolve_policy(spec: str, env_id: str,
                   planner_kwargs: dict | None = None) -> tuple[Any, str, dict]:  # fmt: skip
    """A schedule name or a trained model (its ``model.zip`` or run folder) -> (policy, name,
    env kwargs the policy needs); ``planner_kwargs``: what an mpc's own envs add (a suite
    split's start bed)."""
    if spec in available_schedules():
        probe = VibratoryBedEnv(**env_kwargs_of(env_id))
        return make_schedule(spec, probe), spec, {}
    planner = parse_spec(spec)
    if planner is not None:
        kwargs = {**env_kwargs_of(env_id), **(planner_kwargs or {})}
        policy = MPC(kwargs.pop("task"), env_kwargs=kwargs, **planner)
        return policy, policy.name, {}
    spec = str(shipped_folder(spec))
    check_policy(spec)
    path = Path(spec)
    folder = path if path.is_dir() else path.parent
    from seg_env.agents.ppo import load_model

    config = folder / "config.yml"
    env_kwargs = yaml.safe_load(config.read_text()).get("env_kwargs", {}) if config.exists() else {}
    # the policy's interface only: the env it is run on is the caller's (a model trained on a
    # suite's randomized split is evaluated on the env it is given, as every other policy is)
    return load_model(path), f"ppo:{folder.name}", {k: v for k, v in env_kwargs.items()
                                                    if k in ("obs", "action")}  # fmt: skip


#: Task -> its newest registered id: the CLI's default env.
NEWEST = newest_ids()


def chosen_seeds(args: argparse.Namespace) -> list[int]:
    """``--seed-list`` when given, else the first ``--seeds`` of the evaluation set."""
    if args.seed_list is not None:
        return parse_seed_list(args.seed_list)
    return harness.evaluation_seeds(args.seeds)


def policies_help() -> str:
    """What a policy argument accepts: the schedules, the shipped models, mpc, a run."""
    from seg_env.agents.ppo import shipped_models

    return (f"a schedule ({', '.join(available_schedules())}); a shipped model "
            f"({', '.join(shipped_models()) or 'none'}); mpc or mpc:STREAM:K:H (STREAM one "
            f"of {', '.join(STREAMS)}; K candidates, H cycles of horizon; bare mpc takes "
            "--mpc-*); or a trained model (a run folder or its model.zip)")  # fmt: skip


def shipped_folder(spec: str) -> str | Path:
    """A shipped model's name (agents/models/) -> its folder; anything else as it is."""
    from seg_env.agents.ppo import shipped_models

    return shipped_models().get(spec, spec)


def check_policy(spec: str) -> None:
    """A ``ValueError`` unless ``spec`` names a schedule, mpc, a shipped model or a trained
    model (nothing loaded)."""
    path = Path(shipped_folder(spec))
    folder = path if path.is_dir() else path.parent
    if parse_spec(spec) is not None:
        return
    known = available_schedules()
    if spec not in known and not (folder / "model.zip").exists() and not path.is_file():
        raise ValueError(
            f"policy: got {spec!r}, expected a schedule ({', '.join(known)}), mpc[:STREAM:K:H], "
            "a shipped model (agents/models/) or a trained model (a run folder or model.zip)"
        )


def policy_task(spec: str, env_id: str, seeds: list[int], max_cycles: int,
                record: tuple[int, ...] = (), split: Any = None) -> list:  # fmt: skip
    """One task of a benchmark: ``spec`` on one chunk of seeds, in one native vector env;
    the episodes of the seeds in ``record`` keep their trajectories. ``split``: a suite's
    split (``seg_env.agents.suites.Split``), whose env changes and disturbances apply."""
    planner_kwargs = split.planner_kwargs() if split is not None else None
    policy, name, env_kwargs = resolve_policy(spec, env_id, planner_kwargs)
    set_threads()  # again: loading a model imports torch
    if split is not None:  # the split's env, seen through the model's observation and action
        env_kwargs = {**env_kwargs, **split.env_kwargs()}
    kwargs = {**env_kwargs_of(env_id), **env_kwargs}
    disturbances = split.disturbances if split is not None else ()
    return harness.run_policy(policy, name, kwargs, seeds, max_cycles, record=record,
                              disturbances=disturbances)  # fmt: skip


def run_benchmark(env_id: str, policies: list[str], seeds: list[int], max_cycles: int,
                  out: Path, on: Backend = LOCAL,
                  split: Any = None) -> tuple[list[dict], list[Path]]:  # fmt: skip
    """Every policy on ``seeds``: one task per (policy, chunk of seeds), on ``on``; the
    rows and files in the order of ``policies`` and seeds, whatever order the tasks end in.
    ``split``: a suite's split whose env changes and disturbances apply."""
    task_of(env_id)
    for spec in policies:
        check_policy(spec)
    # the first seed's episodes keep their trajectories: the lift-profile picture draws them
    tasks = [(spec, env_id, chunk, max_cycles, tuple(seeds[:1]), split) for spec in policies
             for chunk in chunks(seeds)]  # fmt: skip
    parts = run_tasks(policy_task, tasks, on, desc="benchmark")
    per_chunk = len(chunks(seeds))
    episodes, rows = [], []
    for k in range(len(policies)):
        result = [e for part in parts[k * per_chunk : (k + 1) * per_chunk] for e in part]
        episodes += result
        rows.append(harness.summarise(result, max_cycles))
    rows.sort(key=lambda r: -r["_return"])
    harness.add_gaps(rows)
    which = "evaluation seeds" if split is None else f"seeds of split {split.name}"
    title = f"{env_id}: {len(seeds)} {which} ({seeds[0]}..{seeds[-1]}), {max_cycles} cycles"
    return rows, harness.write_results(episodes, rows, out, title)


def cmd_benchmark(args: argparse.Namespace) -> int:
    if args.suite is not None:
        return benchmark_suite(args)
    policies = [p for spec in args.policies or available_schedules(args.env)
                for p in mpc_specs(spec, args, both=True)]  # fmt: skip
    seeds = chosen_seeds(args)
    on = backend.from_args(args)
    if on.kind == "ray":
        backend.connect(on)  # a bad --address fails before any file is written
    out = Path(args.out or Path("runs") / "benchmark" / args.env.split("/")[-1])
    with cache.resumable(fresh=args.fresh):
        rows, written = run_benchmark(args.env, policies, seeds, args.max_cycles, out, on)
    print(harness.markdown_table(rows))
    print(f"wrote {', '.join(str(p) for p in written)}")
    return 0


def benchmark_suite(args: argparse.Namespace) -> int:
    """``benchmark --suite``: every baseline (or ``--policies``) on every split."""
    from seg_env.agents.suites import baselines, load_suite, run_suite

    suite = load_suite(args.suite)
    if args.seed_list is not None:
        raise ValueError("--seed-list: a suite fixes its seeds; give --seeds N (the first N of "
                         "each split)")  # fmt: skip
    policies = ([p for spec in args.policies for p in mpc_specs(spec, args, both=True)]
                if args.policies else baselines(suite, args.mpc_k, args.mpc_h))  # fmt: skip
    for spec in policies:
        check_policy(spec)
    on = backend.from_args(args)
    if on.kind == "ray":
        backend.connect(on)
    out = Path(args.out or Path("runs") / "suites" / suite.name)
    with cache.resumable(fresh=args.fresh):
        text, written = run_suite(
            suite, policies, args.seeds, args.max_cycles, out, on, run_benchmark
        )
    print(text)
    print(f"wrote {written[0]} and {len(written) - 1} files of the splits")
    return 0


def mpc_specs(spec: str, args: argparse.Namespace, both: bool) -> list[str]:
    """A bare ``mpc`` -> ``mpc:STREAM:K:H`` from the flags (both streams when ``both`` and
    no --mpc-stream is given); any other spec as it is."""
    if spec != "mpc":
        return [spec]
    if args.mpc_stream:
        streams = [args.mpc_stream]
    else:
        streams = list(STREAMS) if both else [STREAMS[0]]
    return [f"mpc:{s}:{args.mpc_k}:{args.mpc_h}" for s in streams]


def add_mpc_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--mpc-k", type=positive, default=32,
                        help="mpc: candidate plans per decision")  # fmt: skip
    parser.add_argument("--mpc-h", type=positive, default=10, help="mpc: horizon, in cycles")
    parser.add_argument("--mpc-stream", choices=STREAMS,
                        help="mpc: forks copy the random stream (clairvoyant: an oracle) or "
                             "draw fresh ones; unset: clairvoyant for evaluate, both for "
                             "benchmark")  # fmt: skip


def recorded_env(spec: str) -> str | None:
    """The env id a trained model's ``config.yml`` records (a shipped model or a run folder),
    or None for a schedule, mpc or a model without one."""
    if parse_spec(spec) is not None or spec in available_schedules():
        return None
    path = Path(shipped_folder(spec))
    config = (path if path.is_dir() else path.parent) / "config.yml"
    if not config.is_file():
        return None
    return yaml.safe_load(config.read_text()).get("env_id")


def policy_env(spec: str, args: argparse.Namespace, verb: str) -> str:
    """``--env``, or unset the env a trained model's config.yml records (else the newest
    mixing id); a ``ValueError`` when ``--env`` names another env than the model's."""
    trained_on = recorded_env(spec)
    if args.env is None:
        return trained_on or NEWEST["mixing"]
    if trained_on is not None and args.env != trained_on:
        raise ValueError(f"--env: got {args.env!r}, but {args.policy!r} was trained on "
                         f"{trained_on!r} (its config.yml); {verb} it there, or leave --env "
                         "out")  # fmt: skip
    return args.env


def cmd_evaluate(args: argparse.Namespace) -> int:
    if args.episodes is not None:
        args.seeds = args.episodes
    seeds = chosen_seeds(args)
    (spec,) = mpc_specs(args.policy, args, both=False)
    check_policy(spec)
    args.env = policy_env(spec, args, "evaluate")
    _, name, _ = resolve_policy(spec, args.env)
    tasks = [(spec, args.env, chunk, args.max_cycles) for chunk in chunks(seeds)]
    episodes = [e for part in run_tasks(policy_task, tasks, LOCAL, desc="evaluate")
                for e in part]  # fmt: skip
    row = harness.summarise(episodes, args.max_cycles)
    print(harness.markdown_table([row]))
    out = Path(args.out or Path("runs") / "evaluate" / name.replace(":", "_"))
    out.mkdir(parents=True, exist_ok=True)
    stats = [{k: v for k, v in vars(e).items() if k not in harness.NOT_IN_CSV}
             for e in episodes]  # fmt: skip
    (out / "episodes.json").write_text(json.dumps({"env": args.env, "policy": name,
                                                   "episodes": stats}, indent=1))  # fmt: skip
    print(f"wrote {out / 'episodes.json'}")
    return 0


def cmd_dataset(args: argparse.Namespace) -> int:
    from seg_env.agents import dataset

    seeds = chosen_seeds(args)
    (spec,) = mpc_specs(args.policy, args, both=False)
    check_policy(spec)
    args.env = policy_env(spec, args, "record")
    out = Path(args.out) if args.out else dataset.default_root()
    with cache.resumable(fresh=args.fresh):
        made = dataset.make_dataset(spec, args.env, seeds, args.max_cycles, out,
                                    resolve_policy, policy_task, args.mpc_k, args.mpc_h,
                                    force=args.force)  # fmt: skip
    print(f"wrote {made['dataset_id']}: {made['episodes']} episodes, {made['steps']} steps, "
          f"{dataset.human_bytes(made['bytes'])} on disk, in {made['path']}")  # fmt: skip
    print(f"ref_min_score {made['ref_min_score']:.4f} ({made['reference_min']}), "
          f"ref_max_score {made['ref_max_score']:.4f} ({made['reference_max']}), on seeds "
          f"{dataset.describe_seeds(seeds)}")  # fmt: skip
    if made["ref_max_score"] <= made["ref_min_score"]:
        print(f"note: {made['reference_max']} scored no better than random here, so the "
              "normalised score does not run from 0 (random) to 1 (the oracle); more "
              "--mpc-k, --mpc-h or --max-cycles give a stronger oracle")  # fmt: skip
    print(f"load it: {dataset.ROOT_VARIABLE}={made['root']} python -c \"import minari; "
          f"minari.load_dataset('{made['dataset_id']}')\"")  # fmt: skip
    return 0


def cmd_train(args: argparse.Namespace) -> int:
    from seg_env.agents import ppo

    task_of(args.env)
    overrides, env_seed, label = None, None, ""
    if args.suite is not None:
        from seg_env.agents.suites import load_suite

        suite = load_suite(args.suite)
        split = suite.train
        if split.disturbances:
            raise ValueError(f"--suite: {suite.name}'s train split has disturbances, which "
                             "training on the SB3 adapter does not apply")  # fmt: skip
        if task_of(args.env) != suite.task:
            raise ValueError(f"--env: got {args.env!r}, but suite {suite.name} is of the "
                             f"{suite.task} task")  # fmt: skip
        overrides = {"env_kwargs": split.env_kwargs()}
        # env i of training seed s starts at seed start + 1000 s + i, inside the train split
        env_seed = split.seeds.start + 1000 * args.seed
        if args.seed < 0 or env_seed + 999 > split.seeds.stop - 1:
            count = len(split.seeds) // 1000
            raise ValueError(f"--seed: got {args.seed}, expected one of 0..{count - 1} for suite "
                             f"{suite.name}: its train seeds {split.seeds.start}.."
                             f"{split.seeds.stop - 1} give 1000 env seeds to a training seed, "
                             f"so {count} training seeds")  # fmt: skip
        label = f"_{suite.name}"
    name = f"ppo_{args.env.split('/')[-1]}{label}_s{args.seed}"
    out = Path(args.out or Path("runs") / name)
    result = ppo.train(args.env, out, timesteps=args.timesteps, seed=args.seed,
                       config=args.config or ppo.CONFIG, progress=True, overrides=overrides,
                       env_seed=env_seed)  # fmt: skip
    rate = result["timesteps"] / result["seconds"]
    print(f"trained {result['timesteps']} timesteps in {result['seconds']:.1f} s "
          f"({rate:.0f}/s); saved to {out}/model.zip with config.yml")  # fmt: skip
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from seg_env.agents import sweep

    cfg = sweep.load_sweep(args.config)
    on = backend.from_args(args)
    if on.kind == "ray":
        backend.connect(on)  # a bad --address fails before any file is written
    out = Path(args.out or Path("runs") / "sweeps" / cfg.name)
    result, written = sweep.run_sweep(cfg, out, on, args.schedules_file, fresh=args.fresh)
    print((out / "summary.md").read_text())
    print(f"wrote {', '.join(str(p) for p in written)}")
    return 0


DATASET_DESCRIPTION = """\
Write a Minari dataset of one policy's episodes, recorded by the benchmark harness, into
the datasets root --out, as seg_env/<task>/<policy>-v0 (the policy's name as a slug:
mpc:clairvoyant:32:10 becomes mpc-clairvoyant-k32-h10). Each episode keeps its seed; the
infos are the env's, with the nested reward terms as rewards/<term>. ref_min_score is
random's mean return and ref_max_score the clairvoyant mpc's (the policy's K and H when it
is an mpc, else --mpc-k and --mpc-h), on the same seeds: minari.get_normalized_score is the
benchmark's optimality gap. Everything is checked before any episode runs, and nothing is
left half-written."""


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Add train / evaluate / benchmark / dataset / sweep to the ``seg-env`` parser."""
    env_help = f"env id, one of {list(ENV_IDS)}"
    evaluation = (
        f"the evaluation seed set ({harness.EVAL_SEED_BASE}, {harness.EVAL_SEED_BASE + 1}, ...)"
    )
    train = add_command(sub, "train", "train a PPO baseline on the batched VectorEnv")
    train.add_argument("--algo", default="ppo", choices=["ppo"], help="the algorithm")
    train.add_argument("--env", default=NEWEST["mixing"], help=env_help)
    train.add_argument("--config", help="zoo-style hyperparameter file (unset: the bundled "
                       "configs/agents/ppo.yml)")  # fmt: skip
    train.add_argument("--timesteps", type=positive, help="total timesteps (unset: the "
                       "config's n_timesteps)")  # fmt: skip
    train.add_argument("--seed", type=int, default=0, help="training seed")
    train.add_argument("--out", help="output folder (unset: runs/ppo_<env>[_<suite>]_s<seed>)")
    train.add_argument("--suite", help="train on this generalisation suite's train split (a "
                       "bundled suite, configs/suites/, or a suite file): its rules, start bed "
                       "and seeds")  # fmt: skip
    train.set_defaults(run=cmd_train)
    evaluate = add_command(sub, "evaluate", "episode statistics of one policy")
    evaluate.add_argument("policy", help=policies_help())
    evaluate.add_argument("--env", help=env_help + "; unset: the id a trained model's "
                          "config.yml records, else the newest mixing id")  # fmt: skip
    add_seeds(evaluate, 8, evaluation, seed_list=True)
    evaluate.add_argument("--episodes", type=positive, metavar="N",
                          help="an alias of --seeds, kept for older scripts")  # fmt: skip
    evaluate.add_argument("--max-cycles", type=positive, default=200,
                          help="cycles per episode (the tasks' horizon is 200)")  # fmt: skip
    evaluate.add_argument("--out", help="output folder (unset: runs/evaluate/<policy>)")
    add_mpc_options(evaluate)
    add_long_run(evaluate, resumable=False)
    evaluate.set_defaults(run=cmd_evaluate)
    bench = add_command(sub, "benchmark", "compare policies on the evaluation seeds")
    bench.add_argument("--env", default=NEWEST["mixing"], help=env_help)
    bench.add_argument("--policies", nargs="*", metavar="POLICY",
                       help="the policies to compare (unset: every schedule tuned or built in "
                            "for --env). Each is " + policies_help())  # fmt: skip
    add_seeds(bench, 32, evaluation, seed_list=True)
    bench.add_argument("--max-cycles", type=positive, default=200,
                       help="cycles per episode (the tasks' horizon is 200)")  # fmt: skip
    bench.add_argument("--out", help="output folder (unset: runs/benchmark/<env>, or "
                       "runs/suites/<suite> with --suite)")  # fmt: skip
    bench.add_argument("--suite", help="score every baseline (or --policies) on every split of "
                       "this generalisation suite, with the first --seeds seeds of each; writes "
                       "suite.md (normalised scores, the generalisation gap)")  # fmt: skip
    add_mpc_options(bench)
    backend.add_options(bench)
    add_long_run(bench)
    bench.set_defaults(run=cmd_benchmark)
    data = add_command(sub, "dataset", "write a Minari dataset of one policy's episodes on "
                       "the evaluation seeds", description=DATASET_DESCRIPTION)  # fmt: skip
    data.add_argument("policy", help=policies_help())
    data.add_argument("--env", help=env_help + "; unset: the id a trained model's config.yml "
                      "records, else the newest mixing id")  # fmt: skip
    add_seeds(data, 32, evaluation, seed_list=True)
    data.add_argument("--max-cycles", type=positive, default=200,
                      help="cycles per episode (the tasks' horizon is 200)")  # fmt: skip
    data.add_argument("--out", help="the Minari datasets root the dataset goes into, as "
                      "MINARI_DATASETS_PATH (unset: $MINARI_DATASETS_PATH, else "
                      "~/.minari/datasets)")  # fmt: skip
    data.add_argument("--force", action="store_true",
                      help="replace a dataset of the same id already in --out (the new one "
                           "is written aside first, then swapped in)")  # fmt: skip
    add_mpc_options(data)
    add_long_run(data)
    data.set_defaults(run=cmd_dataset)
    sweep = add_command(sub, "sweep", "search a schedule family's parameters (Optuna or Ray "
                        "Tune) for the best fixed schedule")  # fmt: skip
    sweep.add_argument("config", help="a sweep file (configs/sweeps/*.yaml)")
    sweep.add_argument("--out", help="output folder (unset: runs/sweeps/<name>)")
    sweep.add_argument("--schedules-file", help="where the best schedule is written (unset: "
                       "tuned_schedules.yaml in the user folder, $SEG_ENV_HOME, which "
                       "evaluate, benchmark and make baselines read beside the bundled one; "
                       "configs/agents/tuned_schedules.yaml ships it with a release)")  # fmt: skip
    backend.add_options(sweep)
    add_long_run(sweep, resumable=False)
    sweep.add_argument("--fresh", action="store_true",
                       help="start the search again instead of resuming the Optuna study "
                            "stored in the output folder (local backend)")  # fmt: skip
    sweep.set_defaults(run=cmd_sweep)
