"""Progress bars for the long commands (tqdm): shown on a terminal, or everywhere when asked
for (``--progress`` or ``SEG_ENV_PROGRESS=1``), never in a pipe otherwise."""

from __future__ import annotations

import os
from typing import Any

#: Set to 1 to show the bars outside a terminal too (the CLI's ``--progress`` sets it).
FORCE_VARIABLE = "SEG_ENV_PROGRESS"


def force(on: bool = True) -> None:
    """Show the bars outside a terminal too (``on``), or only on one."""
    if on:
        os.environ[FORCE_VARIABLE] = "1"
    else:
        os.environ.pop(FORCE_VARIABLE, None)


def bar(total: int | None = None, desc: str = "", unit: str = "task", **kwargs: Any) -> Any:
    """A ``tqdm`` bar: on a terminal (tqdm's ``disable=None``), or always when forced."""
    from tqdm import tqdm

    forced = os.environ.get(FORCE_VARIABLE) == "1"
    kwargs.setdefault("leave", False)
    return tqdm(total=total, desc=desc, unit=unit, disable=False if forced else None, **kwargs)
