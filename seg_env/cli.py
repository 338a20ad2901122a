"""The ``seg-env`` command line."""

from __future__ import annotations

import argparse
import sys

from seg_env import __version__
from seg_env.scenario import available_scenarios, load_scenario


def _scenarios(_: argparse.Namespace) -> int:
    for name in available_scenarios():
        sc = load_scenario(name)
        print(f"{name:20s} {sc.description}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="seg-env", description=__doc__)
    parser.add_argument("--version", action="version", version=f"seg-env {__version__}")
    sub = parser.add_subparsers(dest="command")
    sub.add_parser("scenarios", help="list the bundled scenarios").set_defaults(run=_scenarios)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``seg-env`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not hasattr(args, "run"):
        parser.print_help()
        return 0
    try:
        return args.run(args)
    except ValueError as err:
        print(f"seg-env: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
