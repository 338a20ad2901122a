"""Where the package reads its bundled data and writes what it makes at run time.

- **Bundled data** (scenarios, agent configs, the tuned schedules shipped with a release, the
  shipped models) is package data of the wheel, read through :mod:`importlib.resources`: the
  repo's top-level ``configs/`` installs as ``seg_env.configs`` and ``agents/models/`` as
  ``seg_env.agents.models``.
- **The user folder** holds what the project writes at run time (``tuned_schedules.yaml`` from
  ``seg-env sweep``, among others). ``SEG_ENV_HOME`` names it; the default is platformdirs'
  user data folder for ``seg_env`` (``~/.local/share/seg_env`` on Linux).
- **User scenarios**: ``SEG_ENV_SCENARIOS`` names a folder (or several, separated by
  ``os.pathsep``) whose ``*.yaml`` files are added to the bundled scenarios; a name found there
  wins over a bundled one.
"""

from __future__ import annotations

import os
from importlib import resources
from importlib.resources.abc import Traversable
from pathlib import Path

HOME_VARIABLE = "SEG_ENV_HOME"
SCENARIOS_VARIABLE = "SEG_ENV_SCENARIOS"


def bundled(*parts: str) -> Traversable:
    """A file or folder of the bundled configs: ``bundled("scenarios", "fig14_medium.yaml")``."""
    node = resources.files("seg_env.configs")
    for part in parts:
        node = node / part
    return node


def bundled_models() -> Traversable:
    """The folder of the shipped models (``agents/models/`` in the repo)."""
    return resources.files("seg_env.agents") / "models"


def user_dir(create: bool = False) -> Path:
    """The user-writable folder: ``$SEG_ENV_HOME``, else platformdirs' user data folder."""
    env = os.environ.get(HOME_VARIABLE)
    if env:
        path = Path(env).expanduser()
    else:
        from platformdirs import user_data_path

        path = user_data_path("seg_env", appauthor=False)
    if create:
        path.mkdir(parents=True, exist_ok=True)
    return path


def user_scenario_dirs() -> list[Path]:
    """The folders named by ``SEG_ENV_SCENARIOS``, in order (earlier ones win)."""
    env = os.environ.get(SCENARIOS_VARIABLE, "")
    return [Path(p).expanduser() for p in env.split(os.pathsep) if p]


def scenario_files() -> dict[str, Traversable]:
    """Scenario name -> its YAML: the bundled ones, then the user's, which win on a clash."""
    files: dict[str, Traversable] = {}
    for item in bundled("scenarios").iterdir():
        if item.name.endswith(".yaml"):
            files[item.name[: -len(".yaml")]] = item
    for folder in reversed(user_scenario_dirs()):
        if folder.is_dir():
            for path in sorted(folder.glob("*.yaml")):
                files[path.stem] = path
    return dict(sorted(files.items()))
