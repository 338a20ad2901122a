"""TorchRL on the registered ids: the specs of torchrl.envs.GymEnv, a batch from a Collector
(TorchRL 0.15's SyncDataCollector) with a random policy and with the example's actor, and the
example's PPO (seg_env.agents.torchrl_ppo) for a few frames."""

from __future__ import annotations

import subprocess
import sys
import warnings

import pytest

with warnings.catch_warnings():
    # TorchRL 0.15's own weight updaters subclass its deprecated WeightUpdaterBase when
    # torchrl.collectors is imported (a DeprecationWarning from TorchRL itself, not from here)
    warnings.filterwarnings("ignore", r"Creating \w+ which inherits from WeightUpdaterBase",
                            DeprecationWarning)  # fmt: skip
    pytest.importorskip("torchrl", reason="the torchrl extra is not installed (make install)")
    import torch
    from torchrl.collectors import Collector
    from torchrl.envs.utils import check_env_specs

    from seg_env import ENV_IDS
    from seg_env.agents import torchrl_ppo

FRAMES = 32


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_gym_env_specs_check(env_id):
    env = torchrl_ppo.make_env(env_id, seed=0)
    check_env_specs(env, seed=0)
    check_env_specs(env.base_env, seed=0)  # the bare GymEnv too
    assert env.action_spec.shape == (5,) and env.action_spec.dtype == torch.float32
    assert env.observation_spec["observation"].dtype == torch.float32
    assert env.full_reward_spec["reward"].dtype == torch.float32  # no DoubleToFloat needed
    env.close()


@pytest.mark.parametrize("policy", ["random", "actor"])
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_collector_gives_one_batch(env_id, policy):
    env = torchrl_ppo.make_env(env_id, seed=0)
    actor = None if policy == "random" else torchrl_ppo.make_actor_critic(env, [16])[0]
    collector = Collector(env, actor, frames_per_batch=FRAMES, total_frames=FRAMES,
                          auto_register_policy_transforms=False)  # fmt: skip
    batches = list(collector)
    collector.shutdown()
    assert len(batches) == 1
    batch = batches[0]
    assert batch.batch_size == (FRAMES,)
    assert env.action_spec.is_in(batch["action"])
    assert torch.isfinite(batch["next", "reward"]).all()
    n_obs = env.observation_spec["observation"].shape[-1]
    assert batch["next", "observation"].shape == (FRAMES, n_obs)
    # StepCounter counts from 1 within an episode; a separation episode may end early
    steps = batch["next", "step_count"].squeeze(-1)
    assert steps[0] == 1 and (steps >= 1).all()
    if policy == "actor":
        assert torch.isfinite(batch["action_log_prob"]).all()  # what ClipPPOLoss reads
    env.close()


def test_example_trains_a_few_frames_in_process():
    result = torchrl_ppo.train(ENV_IDS[-1], frames=2 * FRAMES, frames_per_batch=FRAMES, log=False)
    history = result["history"]
    assert [row["frames"] for row in history] == [FRAMES, 2 * FRAMES]
    assert all(torch.isfinite(torch.tensor(row["loss"])) for row in history)


def test_example_runs_as_a_module():
    result = subprocess.run(
        [sys.executable, "-m", "seg_env.agents.torchrl_ppo", "--frames", str(FRAMES)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr[-3000:]
    assert f"frames {FRAMES}," in result.stdout
    assert "Warning" not in result.stderr, result.stderr[-3000:]
