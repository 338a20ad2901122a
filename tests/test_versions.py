"""Each registered id's behaviour is pinned by a hash of one episode stream.

Seed 0, actions drawn from ``np.random.default_rng(0)``, 300 steps with a reset wherever an
episode ends, in every observation mode; the hash covers the observations, rewards,
terminations, truncations and infos. A failure here means an id changed what it does: register
a new version (``-v<N+1>``) with the new behaviour and keep the old id as it was.
"""

from __future__ import annotations

import hashlib
import warnings
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import seg_env  # noqa: F401  (registers the ids)
from seg_env import ENV_IDS

STEPS = 300
OBS_MODES = ("features", "image", "surface")

# id -> observation mode -> sha256 of the episode stream (see stream_hash).
EXPECTED: dict[str, dict[str, str]] = {
    "seg_env/VibratoryMixing-v1": {
        "features": "bc71431e92eac352ad3ce1611af867346838e224b2be69eb81ee978a256a12ba",
        "image": "60d043dba889493d5a11fa6065105b0290aae7320afbcb31f5755226327a7e69",
        "surface": "bbc5c2e652d938ca4e002d52f1e61914bbefeb606b2f0a8c9e3942a14f43d1a2",
    },
    "seg_env/VibratorySeparation-v1": {
        "features": "368d9b8475226c2b40910dc1844db89a71c590d255596c1974d5a68e7c71425b",
        "image": "ad707eb1fa4c0d6184cc5f50b60a4e69bcb7b2c3b70b6b8b40064b22927437a1",
        "surface": "cd79b81bc389c365777de16074e2ceae63ee4f57c04128e62c4bec8acc4c9633",
    },
}


def _feed(h: Any, value: Any) -> None:
    """Feed ``value`` into the hash in a form that is exact and independent of dict order."""
    if isinstance(value, dict):
        for key in sorted(value):
            h.update(repr(key).encode())
            _feed(h, value[key])
    elif isinstance(value, list | tuple):
        h.update(f"seq{len(value)}".encode())
        for item in value:
            _feed(h, item)
    elif isinstance(value, np.ndarray | np.generic):
        arr = np.ascontiguousarray(value)
        h.update(f"{arr.dtype.str}{arr.shape}".encode())
        h.update(arr.tobytes())
    elif isinstance(value, float):
        h.update(np.float64(value).tobytes())
    else:
        h.update(f"{type(value).__name__}:{value!r}".encode())


def random_action(space: gym.Space, rng: np.random.Generator) -> np.ndarray:
    """An action drawn from ``rng`` for a Box or a MultiDiscrete space."""
    if isinstance(space, gym.spaces.Box):
        return rng.uniform(space.low, space.high).astype(space.dtype)
    if isinstance(space, gym.spaces.MultiDiscrete):
        return rng.integers(0, space.nvec).astype(space.dtype)
    raise TypeError(f"no random action for {space}")


def stream_hash(env_id: str, obs_mode: str, steps: int = STEPS) -> str:
    """The sha256 of ``steps`` steps of ``env_id`` from seed 0 (see the module's docstring)."""
    with warnings.catch_warnings():  # an older version's "out of date" notice
        warnings.simplefilter("ignore", DeprecationWarning)
        env = gym.make(env_id, obs=obs_mode)
    rng = np.random.default_rng(0)
    h = hashlib.sha256()
    obs, info = env.reset(seed=0)
    _feed(h, ("reset", obs, info))
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(random_action(env.action_space, rng))
        _feed(h, (obs, float(reward), bool(terminated), bool(truncated), info))
        if terminated or truncated:
            obs, info = env.reset()
            _feed(h, ("reset", obs, info))
    env.close()
    return h.hexdigest()


@pytest.mark.parametrize("obs_mode", OBS_MODES)
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_version_pinned(env_id: str, obs_mode: str) -> None:
    assert env_id in EXPECTED, f"{env_id} has no pinned hash: add one to tests/test_versions.py"
    got = stream_hash(env_id, obs_mode)
    assert got == EXPECTED[env_id][obs_mode], (
        f"{env_id} (obs={obs_mode!r}) no longer gives the episode stream its version pinned "
        f"(got {got}). Behaviour under a registered id must not change: register a new "
        "version of the id with the new behaviour and keep the old one as it was."
    )


def test_every_registered_id_is_pinned() -> None:
    ours = {i for i in gym.registry if i.startswith("seg_env/")}
    assert ours == set(EXPECTED), f"pinned {sorted(EXPECTED)}, registered {sorted(ours)}"


if __name__ == "__main__":  # print the table to paste into EXPECTED
    for env_id in ENV_IDS:
        print(f'    "{env_id}": {{')
        for mode in OBS_MODES:
            print(f'        "{mode}": "{stream_hash(env_id, mode)}",')
        print("    },")
