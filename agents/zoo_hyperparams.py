"""The PPO hyperparameters of ``configs/agents/ppo.yml`` as a module rl_zoo3 reads by name.

rl_zoo3 takes ``--conf-file`` as a ``.yml``/``.yaml`` path, a ``.py`` path, or else the name of
a module with a ``hyperparams`` dict (env id -> its entry). This module is that dict, built at
import from the bundled YAML (package data, one source), so the recipe needs no clone of the
repo::

    python -m rl_zoo3.train --algo ppo --env seg_env/VibratoryMixing-v1 \\
        --gym-packages seg_env --conf-file seg_env.agents.zoo_hyperparams

Each registered id's entry is what :func:`seg_env.agents.ppo.load_hyperparams` gives (a fresh
copy: rl_zoo3 updates and deletes keys of the entry it picks).
"""

from __future__ import annotations

import copy
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Any

from seg_env.agents.ppo import CONFIG, load_hyperparams
from seg_env.envs.registry import ENV_IDS


def build(path: str | Path | Traversable = CONFIG) -> dict[str, dict[str, Any]]:
    """Registered id -> its resolved entry of the zoo-style file ``path``."""
    return {env_id: copy.deepcopy(load_hyperparams(env_id, path)) for env_id in ENV_IDS}


#: Registered id -> its PPO entry, in rl_zoo3's format (``lin_`` strings, ``!!float``
#: timesteps, a ``policy_kwargs`` string), read from ``configs/agents/ppo.yml``.
hyperparams: dict[str, dict[str, Any]] = build()
