"""The registered env ids: one table of id -> task and pinned keyword arguments.

Each id's behaviour is pinned by ``tests/test_versions.py``; a change to what an id does is a
new version of it (``-v<N+1>``), registered here beside the old one, which keeps its kwargs.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class EnvEntry:
    """One registered id: its task (``seg_env.envs.task.TASKS``) and the keyword arguments its
    registration pins (a newer version pins what changed; an older one keeps its values)."""

    task: str
    version: int
    kwargs: dict[str, Any] = field(default_factory=dict)


#: Every registered id, oldest first within a task. A new version pins nothing itself (it
#: takes the defaults); the older one gets ``kwargs`` that keep what it did, for instance
#: ``{"dynamics": {"intruder_lag": 0.0}}`` if the lag became a default.
ENVS: dict[str, EnvEntry] = {
    "seg_env/VibratoryMixing-v1": EnvEntry("mixing", 1),
    "seg_env/VibratorySeparation-v1": EnvEntry("separation", 1),
}
ENV_IDS: tuple[str, ...] = tuple(ENVS)


def task_of(env_id: str) -> str:
    """The task of a registered id; a ``ValueError`` naming the ids otherwise."""
    if env_id not in ENVS:
        raise ValueError(f"env: got {env_id!r}, expected one of {list(ENV_IDS)}")
    return ENVS[env_id].task


def env_kwargs_of(env_id: str) -> dict[str, Any]:
    """The keyword arguments that build ``env_id``'s env directly (its task and its pins), as
    ``gym.make`` and ``make_vec`` do: every env made from an id outside Gymnasium (the
    harness, PPO, the mpc's planner, the sweep) goes through here."""
    task_of(env_id)  # a ValueError naming the ids
    entry = ENVS[env_id]
    return {"task": entry.task, **entry.kwargs}


def newest_ids() -> dict[str, str]:
    """Task -> its newest registered id."""
    newest: dict[str, str] = {}
    for env_id, entry in ENVS.items():
        if entry.task not in newest or entry.version >= ENVS[newest[entry.task]].version:
            newest[entry.task] = env_id
    return newest


def register_envs() -> None:
    """Register every id of :data:`ENVS` with Gymnasium (idempotent)."""
    from gymnasium.envs.registration import register, registry

    from seg_env.envs.task import TASKS

    for env_id, entry in ENVS.items():
        if env_id not in registry:
            register(
                id=env_id,
                entry_point="seg_env.envs.env:VibratoryBedEnv",
                vector_entry_point="seg_env.envs.vector:VibratoryBedVectorEnv",
                max_episode_steps=TASKS[entry.task].horizon,
                kwargs={"task": entry.task, **entry.kwargs},
            )
