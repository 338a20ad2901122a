"""``mpc``: receding-horizon search on the exact state of each env (an upper reference).

At every cycle, for each env, the planner forks the env's exact state (``get_state``) into K
candidate lattices of one native vector env and rolls each candidate lift profile H cycles
ahead in one batched call per cycle (every env's K candidates in the same call), then
applies the first action of the best. A candidate holds one profile for the whole horizon:

- the *bank*: the fixed schedules' steady profiles (``uniform`` at 0..5 rows, ``centre_peaked``,
  ``inverse`` and the tuned schedules of the env's task), then
- random perturbations of the env's last choice (Gaussian, ``sigma`` in action units, from a
  generator seeded by the env's own stream state, so a run is reproducible and independent
  of how envs are batched).

A candidate's score is its H-cycle return plus an end-of-horizon value, because H is much
shorter than an episode (``value``):

- mixing: ``-segregation_weight * |S_H| * (cycles left after the horizon)``, the cost of
  holding the end state's segregation for the rest of the episode;
- separation: ``time_cost * rise_cycles * Phi_H``, where ``Phi`` (the env's potential, minus
  the intruders' mean burial, 0 when all are up) times ``rise_cycles`` (20: about the cycles a
  steady lift takes to bring the intruders up from the floor) estimates the cycles still to
  pay; a candidate that ends the episode inside the horizon scores its return alone.

Forks either copy the env's random stream (``stream="clairvoyant"``: each fork's future is
the env's own under the same actions, an oracle and an upper bound) or draw a fresh one
(``stream="fresh"``: one stream derived from the env's stream state, the same for all K
candidates, so they are compared on common random numbers and a decision does not depend on
which envs share the batch: an honest controller that cannot see the draws to come). A
clairvoyant fork also keeps the env's rules (an episode's drawn ``randomize`` values, which
``get_state`` carries); a fresh one plans with the nominal rules of the planner's own env
kwargs, so it meets the same model mismatch as a learned policy. The
horizon stops at the episode's end. The mixing end value counts the segregation still to
pay, not the energy of holding the lift (a bias towards lifts that mix, documented rather
than fixed).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from seg_env.envs.task import POTENTIAL, S_INDEX

STREAMS = ("clairvoyant", "fresh")
RISE_CYCLES = 20.0  # separation's end value: cycles per unit of potential still to gain


class MPC:
    """The planner; ``plan(venv, live)`` gives the actions of every env of ``venv`` (a
    :class:`~seg_env.envs.vector.VibratoryBedVectorEnv`) for this cycle."""

    def __init__(self, task: str, k: int = 32, horizon: int = 10, stream: str = "clairvoyant",
                 sigma: float = 0.3, env_kwargs: dict | None = None) -> None:  # fmt: skip
        if stream not in STREAMS:
            raise ValueError(f"stream: got {stream!r}, expected one of {list(STREAMS)}")
        for name, value in (("k", k), ("horizon", horizon)):
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"mpc {name}: got {value!r}, expected a positive integer")
        self.task = task
        self.k = k
        self.horizon = horizon
        self.stream = stream
        self.sigma = float(sigma)
        self.env_kwargs = dict(env_kwargs or {})
        self.name = f"mpc:{stream}:K{k}:H{horizon}"
        self._planner = None
        self._bank: np.ndarray | None = None
        self.predicted: dict[int, float] = {}
        self._last: np.ndarray | None = None

    # ------------------------------------------------------------------ candidates

    def bank(self, venv: Any) -> np.ndarray:
        """The schedules' steady profiles, as actions ``(b, n_zones)``."""
        from seg_env.agents.schedules import make_schedule, tuned_schedules
        from seg_env.envs.registry import ENVS

        base = venv.unwrapped
        rows = [np.full(base.n_zones, float(h)) for h in range(0, base.max_lift + 1)]
        tuned = [name for name, entry in tuned_schedules().items()
                 if entry.get("env") in ENVS and ENVS[entry["env"]].task == self.task]  # fmt: skip
        for name in ("centre_peaked", "inverse", *tuned):
            schedule = make_schedule(name, venv)
            rows.append(np.asarray(schedule.lifts(0, np.zeros(1)), float))
        return np.stack([np.clip(r, 0, base.max_lift) / base.max_lift * 2 - 1 for r in rows])

    def candidates(self, bank: np.ndarray, last: np.ndarray, seed: int) -> np.ndarray:
        """``k`` candidate actions: the bank (cut to ``k``), then perturbations of ``last``."""
        rng = np.random.default_rng(seed)
        extra = max(self.k - bank.shape[0], 0)
        noise = rng.normal(0.0, self.sigma, (extra, last.size))
        out = np.concatenate([bank[: self.k], np.clip(last + noise, -1.0, 1.0)])
        return out.astype(np.float32)

    # ------------------------------------------------------------------ planning

    def planner(self, venv: Any, n: int) -> Any:
        from seg_env.envs.vector import VibratoryBedVectorEnv

        if self._planner is None or self._planner.num_envs != n * self.k:
            if self._planner is not None:
                self._planner.close()
            self._planner = VibratoryBedVectorEnv(num_envs=n * self.k, max_episode_steps=None,
                                                  task=self.task, **self.env_kwargs)  # fmt: skip
        return self._planner

    def value(self, summary: np.ndarray, cycles_left: np.ndarray) -> np.ndarray:
        """The end-of-horizon value of each planner lattice (see the module docstring)."""
        p = self._planner.beds.params
        if self.task == "mixing":
            return -p.segregation_weight * np.abs(summary[:, S_INDEX]) * cycles_left
        return p.time_cost * RISE_CYCLES * summary[:, POTENTIAL]

    def plan(self, venv: Any, live: np.ndarray) -> np.ndarray:
        """This cycle's action of every env of ``venv`` (the envs not ``live`` get zeros)."""
        n = venv.num_envs
        base = venv.unwrapped
        actions = np.zeros((n, base.n_zones), np.float32)
        rows = np.flatnonzero(live)
        if rows.size == 0:
            return actions
        if self._last is None or self._last.shape[0] != n:
            self._last = np.zeros((n, base.n_zones), np.float32)
        planner = self.planner(venv, rows.size)
        if self._bank is None:
            self._bank = self.bank(venv)
        bank = self._bank
        cand = np.zeros((rows.size * self.k, base.n_zones), np.float32)
        elapsed = np.zeros(rows.size * self.k)
        for j, i in enumerate(rows):
            state = venv.get_state(int(i))
            block = np.arange(j * self.k, (j + 1) * self.k)
            if self.stream == "clairvoyant":
                planner.fork(state, block, keep_stream=True)
            else:  # one fresh stream for all K: common random numbers, batch-independent
                planner.fork(state, block, keep_stream=False, stream_key=0)
                # and the nominal rules: an env's drawn ones (randomize) are not seen
                planner.beds.set_overrides(block)
            seed = int(state["engine"]["rng"][0])
            cand[block] = self.candidates(bank, self._last[i], seed)
            elapsed[block] = venv.elapsed_steps[i]
        total = np.zeros(rows.size * self.k)
        limit = venv.max_episode_steps or base.horizon
        alive = np.ones(rows.size * self.k, bool)
        for t in range(self.horizon):
            alive &= elapsed + t < limit  # no cycles past the episode's end
            if not alive.any():
                break
            _, rewards, terminated, _, _ = planner.advance(cand, alive)
            total += np.where(alive, rewards, 0.0)
            alive &= ~terminated
        left = np.maximum(limit - elapsed - self.horizon, 0.0)
        score = total + np.where(alive, self.value(planner.beds.summary, left), 0.0)
        best = score.reshape(rows.size, self.k).argmax(axis=1)
        chosen = np.arange(rows.size) * self.k + best
        actions[rows] = cand[chosen]
        self._last[rows] = actions[rows]
        #: the chosen candidates' H-cycle returns (without the end value), by env
        self.predicted = dict(zip(rows.tolist(), total[chosen].tolist(), strict=True))
        return actions

    def reset(self) -> None:
        self._last = None

    def close(self) -> None:
        if self._planner is not None:
            self._planner.close()
            self._planner = None


def parse_spec(spec: str) -> dict[str, Any] | None:
    """``mpc[:STREAM[:K[:H]]]`` -> the planner's keywords, or None for another spec."""
    parts = spec.split(":")
    if parts[0] != "mpc":
        return None
    out: dict[str, Any] = {}
    try:
        if len(parts) > 1:
            out["stream"] = parts[1]
        if len(parts) > 2:
            out["k"] = int(parts[2].removeprefix("K"))
        if len(parts) > 3:
            out["horizon"] = int(parts[3].removeprefix("H"))
    except ValueError:
        raise ValueError(f"policy: got {spec!r}, expected mpc:STREAM:K:H "
                         "(e.g. mpc:clairvoyant:32:10)") from None  # fmt: skip
    if len(parts) > 4 or out.get("stream", "clairvoyant") not in STREAMS:
        raise ValueError(f"policy: got {spec!r}, expected mpc:STREAM:K:H with STREAM one of "
                         f"{list(STREAMS)}")  # fmt: skip
    return out
