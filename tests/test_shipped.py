"""The shipped PPO baselines (agents/models/, written by `make baselines`) run by name and
replay to the returns recorded with them."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from seg_env.agents.cli import policy_task, resolve_policy
from seg_env.agents.ppo import shipped_models

RE_RECORD = ("re-record the shipped models with `make baselines` whenever the dynamics, the "
             "task or the observation change")  # fmt: skip


def test_the_benchmark_models_are_shipped_and_small():
    models = shipped_models()
    for task in ("mixing", "separation"):
        assert {f"ppo-{task}-s{seed}" for seed in range(3)} <= set(models)
    size = sum(f.stat().st_size for folder in models.values() for f in folder.iterdir())
    assert size < 2.5 * 2**20, f"{size / 2**20:.1f} MiB of models"


@pytest.mark.parametrize("name", ["ppo-separation-s0", "ppo-mixing-s0"])
def test_a_shipped_model_replays_to_its_recorded_return(name):
    folder = shipped_models()[name]
    record = yaml.safe_load((folder / "record.yml").read_text())
    _, label, env_kwargs = resolve_policy(name, record["env"])  # by name, no training
    assert label == f"ppo:{name}"
    episodes = policy_task(name, record["env"], record["seeds"], record["max_cycles"])
    got = np.array([e.episode_return for e in episodes])
    want = np.array(record["returns"])
    # actions round to whole rows: a tiny float difference can flip one and change a run
    same = np.isclose(got, want, rtol=1e-6, atol=1e-6)
    assert same.sum() >= len(want) - 1, f"{name}: {got.round(4)} against {want}: {RE_RECORD}"
    assert abs(got.mean() - want.mean()) <= 0.05 * abs(want.mean()) + 0.5, RE_RECORD
