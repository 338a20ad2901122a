"""PPO with TorchRL on a seg_env id: a short example of the field's other trainer.

    python -m seg_env.agents.torchrl_ppo --frames 20480 [--env seg_env/VibratorySeparation-v1]

TorchRL's recipe on the registered Gymnasium env: ``GymEnv`` (one env; its observation, action
and reward are float32 already, so no ``DoubleToFloat``) in a ``TransformedEnv`` that counts
steps and sums rewards, a ``ProbabilisticActor`` with a ``TanhNormal`` over the Box(-1, 1)
action, a ``ValueOperator``, a ``Collector`` (TorchRL 0.15's name for the single-process
collector that earlier releases called ``SyncDataCollector``), ``GAE``, ``ClipPPOLoss`` and a
replay buffer sampled without replacement for the minibatches of each epoch. The
hyperparameters are the env's entry of ``configs/agents/ppo.yml`` (what ``seg-env train`` and
rl_zoo3 use): gamma, GAE lambda, the linear learning rate, clip range, epochs, minibatch
size, entropy coefficient and hidden layers; a batch is ``n_envs * n_steps`` frames unless
``--frames-per-batch`` says otherwise. Unlike SB3's policy, the scale of the Gaussian depends
on the observation (``NormalParamExtractor``) and the action is squashed by a tanh, not
clipped. It needs the ``torchrl`` extra (``make install``).
"""

from __future__ import annotations

import argparse
from typing import Any

import torch
from tensordict.nn import NormalParamExtractor, TensorDictModule
from torch import nn
from torchrl.collectors import Collector
from torchrl.data import LazyTensorStorage, ReplayBuffer, SamplerWithoutReplacement
from torchrl.envs import GymEnv, RewardSum, StepCounter, TransformedEnv
from torchrl.modules import MLP, ProbabilisticActor, TanhNormal, ValueOperator
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE

import seg_env  # noqa: F401  (registers the seg_env/... ids with Gymnasium)
from seg_env.agents.ppo import load_hyperparams, sb3_kwargs
from seg_env.envs.registry import ENV_IDS, newest_ids


def make_env(env_id: str, seed: int | None = None) -> TransformedEnv:
    """``env_id`` as a TorchRL env, with ``step_count`` and ``episode_reward`` entries."""
    env = TransformedEnv(GymEnv(env_id), StepCounter())
    env.append_transform(RewardSum())
    if seed is not None:
        env.set_seed(seed)
    return env


def make_actor_critic(
    env: TransformedEnv, net_arch: list[int]
) -> tuple[ProbabilisticActor, ValueOperator]:
    """A tanh-Gaussian policy over the env's action box and a state-value network."""
    n_obs, n_actions = env.observation_spec["observation"].shape[-1], env.action_spec.shape[-1]
    body = MLP(in_features=n_obs, out_features=2 * n_actions, num_cells=net_arch,
               activation_class=nn.Tanh)  # fmt: skip
    params = TensorDictModule(
        nn.Sequential(body, NormalParamExtractor()), in_keys=["observation"],
        out_keys=["loc", "scale"],
    )  # fmt: skip
    box = env.action_spec.space
    actor = ProbabilisticActor(
        params, in_keys=["loc", "scale"], spec=env.action_spec, distribution_class=TanhNormal,
        distribution_kwargs={"low": box.low, "high": box.high}, return_log_prob=True,
    )  # fmt: skip
    critic = ValueOperator(
        MLP(in_features=n_obs, out_features=1, num_cells=net_arch, activation_class=nn.Tanh),
        in_keys=["observation"],
    )
    return actor, critic


def train(env_id: str = newest_ids()["mixing"], frames: int = 20_480,
          frames_per_batch: int | None = None, seed: int = 0,
          log: bool = True) -> dict[str, Any]:  # fmt: skip
    """Train PPO for ``frames`` env steps (rounded down to whole batches, at least one);
    returns the actor and one row of statistics per batch."""
    hyper = load_hyperparams(env_id)
    kwargs = sb3_kwargs(hyper)  # lin_ schedules as callables, policy_kwargs as a dict
    learning_rate = kwargs["learning_rate"]  # of SB3's progress_remaining, 1 -> 0
    rate = learning_rate if callable(learning_rate) else lambda _: float(learning_rate)
    per_batch = min(frames_per_batch or int(hyper["n_envs"]) * int(hyper["n_steps"]), frames)
    minibatch = min(int(hyper["batch_size"]), per_batch)
    n_batches = max(frames // per_batch, 1)
    torch.manual_seed(seed)
    env = make_env(env_id, seed)
    actor, critic = make_actor_critic(env, list(kwargs["policy_kwargs"]["net_arch"]))
    # auto_register_policy_transforms: an MLP policy needs no env transform (TorchRL 0.15 asks
    # every collector to choose, as its default becomes True, appending InitTracker, in 0.16)
    collector = Collector(
        env, actor, frames_per_batch=per_batch, total_frames=n_batches * per_batch,
        split_trajs=False, auto_register_policy_transforms=False,
    )  # fmt: skip
    buffer = ReplayBuffer(
        storage=LazyTensorStorage(max_size=per_batch), sampler=SamplerWithoutReplacement(),
        batch_size=minibatch,
    )  # fmt: skip
    advantage = GAE(gamma=hyper["gamma"], lmbda=hyper["gae_lambda"], value_network=critic,
                    average_gae=True)  # fmt: skip
    # critic_coeff and loss_critic_type: SB3's vf_coef 0.5 on a squared error
    loss_module = ClipPPOLoss(
        actor_network=actor, critic_network=critic, clip_epsilon=hyper["clip_range"],
        entropy_bonus=hyper["ent_coef"] > 0, entropy_coeff=hyper["ent_coef"],
        critic_coeff=0.5, loss_critic_type="l2",
    )  # fmt: skip
    optimiser = torch.optim.Adam(loss_module.parameters(), lr=rate(1.0))
    history = []
    for i, batch in enumerate(collector):
        for group in optimiser.param_groups:
            group["lr"] = rate(1.0 - i / n_batches)
        with torch.no_grad():
            advantage(batch)  # "advantage" and "value_target", once per batch as SB3 does
        buffer.extend(batch.reshape(-1))
        for _ in range(int(hyper["n_epochs"])):
            for _ in range(per_batch // minibatch):
                losses = loss_module(buffer.sample())
                total = sum(value for key, value in losses.items() if key.startswith("loss_"))
                optimiser.zero_grad()
                total.backward()
                nn.utils.clip_grad_norm_(loss_module.parameters(), 0.5)  # SB3's max_grad_norm
                optimiser.step()
        ended = batch["next", "done"].squeeze(-1)
        returns = batch["next", "episode_reward"][ended]  # RewardSum's sum at an episode's end
        row = {
            "frames": (i + 1) * per_batch,
            "mean_reward": batch["next", "reward"].mean().item(),
            "episodes": int(ended.sum()),
            "mean_return": returns.mean().item() if len(returns) else float("nan"),
            "loss": total.item(),
        }
        history.append(row)
        if log:
            print(", ".join(f"{key} {value:.4g}" if isinstance(value, float) else f"{key} {value}"
                            for key, value in row.items()))  # fmt: skip
    collector.shutdown()
    env.close()
    return {"actor": actor, "history": history}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--env", default=newest_ids()["mixing"], choices=list(ENV_IDS))
    parser.add_argument("--frames", type=int, default=20_480, help="total env steps")
    parser.add_argument("--frames-per-batch", type=int, help="env steps per PPO update "
                        "(unset: the config's n_envs * n_steps)")  # fmt: skip
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    train(args.env, args.frames, args.frames_per_batch, args.seed)


if __name__ == "__main__":
    main()
