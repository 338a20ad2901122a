"""The conventions every ``seg-env`` command shares, in one place.

- ``--seeds N`` is a count: the first N seeds of the command's own seed set.
- ``--seed-list`` gives explicit seeds: ``1000-1031`` or ``3,5,7``.
- Every option has a help text, and argparse's formatter shows its default.
- Long commands show progress on a terminal (``--progress`` everywhere) and keep finished
  tasks under ``runs/cache`` (``--fresh`` computes them again).
"""

from __future__ import annotations

import argparse
from typing import Any


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """argparse's defaults in every help, the description's line breaks kept."""

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        return "".join(indent + line for line in text.splitlines(keepends=True))


def add_command(sub: Any, name: str, help: str, description: str | None = None) -> Any:
    """A subcommand parser with the shared help formatter."""
    return sub.add_parser(name, help=help, description=description or help,
                          formatter_class=HelpFormatter)  # fmt: skip


def positive(text: str) -> int:
    """An argparse type: a positive integer."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"got {text!r}, expected a positive integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"got {value}, expected a positive integer")
    return value


def add_seeds(parser: argparse.ArgumentParser, default: int, what: str,
              seed_list: bool = False) -> None:  # fmt: skip
    """``--seeds N`` (a count of ``what``) and, when ``seed_list``, ``--seed-list``."""
    parser.add_argument("--seeds", type=positive, default=default, metavar="N",
                        help=f"how many seeds: the first N of {what}")  # fmt: skip
    if seed_list:
        parser.add_argument("--seed-list", metavar="SEEDS",
                            help="explicit seeds instead of --seeds: 'a-b' (a range, both "
                                 "included) or a comma list such as '3,5,7'")  # fmt: skip


def parse_seed_list(text: str) -> list[int]:
    """``"a-b"`` -> a..b (both included); ``"1,5,9"`` -> those seeds; ``"7"`` -> [7]."""
    try:
        if "," not in text and "-" in text:
            lo, hi = (int(v) for v in text.split("-", 1))
            if lo < 0 or hi < lo:
                raise ValueError
            return list(range(lo, hi + 1))
        seeds = [int(v) for v in text.split(",")]
        if min(seeds) < 0:
            raise ValueError
    except ValueError:
        raise ValueError(f"--seed-list: got {text!r}, expected 'a-b' (0 <= a <= b) or a comma "
                         "list of non-negative integers") from None  # fmt: skip
    return seeds


def add_long_run(parser: argparse.ArgumentParser, resumable: bool = True) -> None:
    """``--progress`` and, for commands that keep their finished tasks, ``--fresh``."""
    parser.add_argument(
        "--progress",
        action="store_true",
        help="show progress bars even when the output is not a terminal",
    )
    if resumable:
        parser.add_argument("--fresh", action="store_true",
                            help="compute every task again instead of taking finished ones "
                                 "from runs/cache (the new results are stored)")  # fmt: skip
