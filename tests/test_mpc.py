"""The mpc planner (agents/mpc.py): its clairvoyant forks are exact, and a tiny one beats
`random`."""

from __future__ import annotations

import numpy as np
import pytest

from seg_env.agents import harness
from seg_env.agents.mpc import MPC, parse_spec
from seg_env.agents.schedules import make_schedule
from seg_env.envs.vector import VibratoryBedVectorEnv


@pytest.mark.parametrize("task", ["separation", "mixing"])
def test_clairvoyant_forks_predict_the_env_exactly(task):
    """Fork, step with the chosen action, compare: the planner's H-cycle return of the
    candidate it chose is what the env itself returns under that action, to the last bit,
    and the planner's lattice ends in the env's state."""
    horizon = 4
    venv = VibratoryBedVectorEnv(num_envs=2, max_episode_steps=200, task=task)
    venv.reset(seed=[10_000, 10_001])
    venv.step(np.zeros((2, venv.n_zones), np.float32))  # not at the start bed
    planner = MPC(task, k=6, horizon=horizon, stream="clairvoyant")
    live = np.ones(2, bool)
    actions = planner.plan(venv, live)
    forks = planner.planner(venv, 2)
    returned = np.zeros(2)
    ended = np.zeros(2, bool)
    for _ in range(horizon):
        _, rewards, terminated, _, _ = venv.advance(actions, ~ended)
        returned += np.where(ended, 0.0, rewards)
        ended |= terminated
    for i in range(2):
        assert returned[i] == planner.predicted[i]
    # and the fork itself: a fresh clairvoyant fork stepped like the env lands in its state
    state = venv.get_state(0)
    forks.fork(state, [0], keep_stream=True)
    a = np.full((forks.num_envs, venv.n_zones), 0.5, np.float32)
    forks.advance(a, np.eye(1, forks.num_envs, 0, bool)[0])
    venv.advance(a[:2], np.array([True, False]))
    mine, theirs = venv.get_state(0)["engine"], forks.get_state(0)["engine"]
    for key in mine:
        assert np.array_equal(mine[key], theirs[key]), key


@pytest.mark.parametrize("stream", ["fresh", "clairvoyant"])
def test_an_mpc_episode_does_not_depend_on_its_batch(stream):
    """A seed's return is the same alone and beside another seed (fresh forks draw one stream
    per env from its own state, not from the lattice they land in)."""
    alone = harness.run_policy(MPC("separation", k=4, horizon=2, stream=stream), "mpc",
                               {"task": "separation"}, [10_001], 25)  # fmt: skip
    pair = harness.run_policy(MPC("separation", k=4, horizon=2, stream=stream), "mpc",
                              {"task": "separation"}, [10_000, 10_001], 25)  # fmt: skip
    assert pair[1].episode_return == alone[0].episode_return


def test_fresh_forks_share_one_stream_that_is_not_the_envs():
    venv = VibratoryBedVectorEnv(num_envs=1, max_episode_steps=200, task="mixing")
    venv.reset(seed=10_000)
    forks = VibratoryBedVectorEnv(num_envs=4, max_episode_steps=None, task="mixing")
    state = venv.get_state(0)
    forks.fork(state, [0, 1, 2, 3], keep_stream=False, stream_key=0)
    streams = {int(forks.get_state(i)["engine"]["rng"][0]) for i in range(4)}
    assert len(streams) == 1 and int(state["engine"]["rng"][0]) not in streams
    forks.fork(state, [0, 1, 2, 3], keep_stream=False)  # without a key: one per lattice
    assert len({int(forks.get_state(i)["engine"]["rng"][0]) for i in range(4)}) == 4


def test_a_tiny_mpc_beats_random_on_a_fixed_seed():
    probe = VibratoryBedVectorEnv(num_envs=1, task="separation")
    random = harness.run_policy(make_schedule("random", probe), "random",
                                {"task": "separation"}, [10_000], 200)  # fmt: skip
    mpc = harness.run_policy(MPC("separation", k=8, horizon=3), "mpc", {"task": "separation"},
                             [10_000], 200)  # fmt: skip
    assert mpc[0].episode_return > random[0].episode_return


@pytest.mark.parametrize("spec", ["mpc:psychic", "mpc:fresh:x", "mpc:fresh:8:2:1"])
def test_a_bad_mpc_spec_names_it(spec):
    with pytest.raises(ValueError, match="mpc:STREAM:K:H"):
        parse_spec(spec)
    assert parse_spec("mpc:fresh:8:3") == {"stream": "fresh", "k": 8, "horizon": 3}
    assert parse_spec("uniform") is None


def test_benchmark_runs_both_mpc_modes_with_the_flags(tmp_path):
    from seg_env.agents.cli import mpc_specs, run_benchmark
    from seg_env.cli import build_parser

    args = build_parser().parse_args(["benchmark", "--policies", "mpc", "--mpc-k", "4",
                                      "--mpc-h", "2"])  # fmt: skip
    specs = mpc_specs("mpc", args, both=True)
    assert specs == ["mpc:clairvoyant:4:2", "mpc:fresh:4:2"]
    rows, _ = run_benchmark("seg_env/VibratorySeparation-v1", ["random", *specs],
                            [10_000, 10_001], 30, tmp_path)  # fmt: skip
    names = {r["policy"] for r in rows}
    assert {"mpc:clairvoyant:K4:H2", "mpc:fresh:K4:H2", "random"} == names
    assert all("gap" in r for r in rows)  # random and the oracle are both there
