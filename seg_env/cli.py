"""The ``seg-env`` command line: each subcommand is a thin call into the package."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from seg_env import __version__, backend, cache, progress
from seg_env.cliargs import HelpFormatter, add_command, add_long_run, add_seeds, positive
from seg_env.scenario import FrictionProfile, Scenario, available_scenarios, load_scenario

DEFAULT_SCENARIO = "fig14_medium"


def _scenarios(_: argparse.Namespace) -> int:
    for name in available_scenarios():
        print(f"{name:20s} {load_scenario(name).description}")
    return 0


def scenario_with_options(args: argparse.Namespace) -> Scenario:
    """The scenario named on the command line, with --h and --profile applied."""
    scenario = load_scenario(args.scenario)
    changes = {}
    if args.profile == "uniform":
        changes["shape"] = "uniform"
    elif args.profile == "wall" and scenario.container.profile.shape == "uniform":
        changes["shape"] = FrictionProfile.shape
    if args.h is not None:
        changes["amplitude"] = args.h
    return scenario.with_profile(**changes) if changes else scenario


def _simulate(args: argparse.Namespace) -> int:
    from seg_env import simulate

    scenario = scenario_with_options(args)
    cycles = scenario.cycles if args.cycles is None else args.cycles
    if cycles < 0:
        raise ValueError(f"--cycles: got {cycles}, expected a non-negative integer")
    out = Path(args.out) if args.out else Path("runs") / scenario.name
    keep = max(1, cycles // 100)  # at most ~100 GIF frames
    record = simulate.run(scenario, cycles, seed=args.seed, keep_every=keep, progress=True)
    written = simulate.write_outputs(record, out)
    print(f"scenario {scenario.name}, seed {args.seed}, {cycles} cycles, lift "
          f"{scenario.lift_profile().tolist()}")  # fmt: skip
    print(f"T_first: {simulate.describe(record.t_first, record)}")
    print(f"T_all:   {simulate.describe(record.t_all, record)}")
    print(f"run time: {record.seconds:.2f} s")
    print(f"wrote {len(written)} files to {out}/: " + ", ".join(p.name for p in written))
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    from seg_env.lab import reproduce

    figures = list(reproduce.FIGURES) if args.figure == "all" else [args.figure]
    on = backend.from_args(args)
    if on.kind == "ray":
        backend.connect(on)  # a bad --address fails before any file is written
    with backend.use(on), cache.resumable(fresh=args.fresh):
        path = reproduce.reproduce(
            figures, args.seeds, args.max_cycles, Path(args.out), seed_set=args.seed_set
        )
    print(f"wrote {path}")
    return 0


def _crosscheck(args: argparse.Namespace) -> int:
    from seg_env.lab import crosscheck

    figures = list(crosscheck.FIGURES) if args.figure == "all" else [args.figure]
    on = backend.from_args(args)
    if on.kind == "ray":
        backend.connect(on)
    else:
        on = backend.Backend("local", num_cpus=args.jobs)
    with cache.resumable(fresh=args.fresh):
        path = crosscheck.crosscheck(figures, args.seeds, args.max_cycles, Path(args.out), on)
    print(f"wrote {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    from seg_env.lab.crosscheck import FIGURES as CROSSCHECK_FIGURES
    from seg_env.lab.reproduce import FIGURES as REPRODUCE_FIGURES
    from seg_env.lab.reproduce import SEED_SETS

    parser = argparse.ArgumentParser(
        prog="seg-env",
        description="Size segregation in a tapped granular bed (CA model), and its control.",
        formatter_class=HelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"seg-env {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    add_command(sub, "scenarios", "list the scenarios (bundled and SEG_ENV_SCENARIOS')"
                ).set_defaults(run=_scenarios)  # fmt: skip
    sim = add_command(sub, "simulate", "run a scenario; write metrics and pictures")
    sim.add_argument("scenario", nargs="?", default=DEFAULT_SCENARIO,
                     help="a scenario name (seg-env scenarios) or a YAML file")  # fmt: skip
    sim.add_argument("--cycles", type=int, help="tapping cycles (unset: the scenario's)")
    sim.add_argument("--seed", type=int, default=0, help="random seed of the run")
    sim.add_argument("--h", type=int, help="centre lift amplitude h in rows (unset: the "
                     "scenario's)")  # fmt: skip
    sim.add_argument(
        "--profile",
        choices=["wall", "uniform"],
        help="wall-friction profile or uniform lift (unset: the scenario's)",
    )
    sim.add_argument("--out", help="output folder (unset: runs/<scenario>)")
    add_long_run(sim, resumable=False)
    sim.set_defaults(run=_simulate)
    rep = add_command(sub, "reproduce", "the paper's figures beside the model's results "
                      "(docs/reproduction.md)")  # fmt: skip
    rep.add_argument("figure", nargs="?", default="all", choices=[*REPRODUCE_FIGURES, "all"],
                     help="which section to run")  # fmt: skip
    add_seeds(rep, 32, "the seed set per scenario (--seed-set)")
    rep.add_argument("--seed-set", choices=SEED_SETS, default=SEED_SETS[0],
                     help="the figures' seeds (seg_env.lab.seeds)")  # fmt: skip
    rep.add_argument(
        "--max-cycles",
        type=positive,
        default=200,
        help="cycle cap: runs that have not segregated by then are censored",
    )
    rep.add_argument("--out", default="docs", help="folder of reproduction.md and images/")
    backend.add_options(rep)
    add_long_run(rep)
    rep.set_defaults(run=_reproduce)
    cross = add_command(sub, "crosscheck", "the CA beside a DEM reference (docs/crosscheck.md; "
                        "needs seg_env[dem])")  # fmt: skip
    cross.add_argument("figure", nargs="?", default="all", choices=[*CROSSCHECK_FIGURES, "all"],
                       help="which section to run")  # fmt: skip
    add_seeds(cross, 4, "the test seeds (seg_env.lab.seeds)")
    cross.add_argument(
        "--max-cycles",
        type=positive,
        default=200,
        help="cycle cap: runs that have not segregated by then are censored",
    )
    cross.add_argument(
        "--jobs",
        type=positive,
        default=os.cpu_count() or 1,
        help="local worker processes (--backend local)",
    )
    cross.add_argument("--out", default="docs", help="folder of crosscheck.md and images/")
    backend.add_options(cross)
    add_long_run(cross)
    cross.set_defaults(run=_crosscheck)
    try:
        from seg_env.agents.cli import add_commands
    except ImportError:  # the agents are not installed: the engine commands still work
        pass
    else:
        add_commands(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``seg-env`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not hasattr(args, "run"):
        parser.print_help()
        return 0
    if getattr(args, "progress", False):
        progress.force()
    try:
        return args.run(args)
    except ValueError as err:
        print(f"seg-env: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
