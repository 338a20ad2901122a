"""Rules per lattice (`make bench`), measured in one run.

1. The native vector env at N = 16, four rule sets (one fall rule, `rigid`; restitution,
   friction, angle of repose and the profile's edge ratio) spread over the lattices, against
   the same four sets each shared by all lattices (pooled), on 1 and 2 threads: time per
   sub-step, the median of 5 interleaved repeats on the same actions. Target: at most 1.1x
   on one thread (the 2-thread figure is printed beside it).
2. The same env with shared rules against the code before rules per lattice (a git worktree of
   ``BASE``, the parent of the commit that brought them), both timed in subprocesses of the
   same script, 5 interleaved repeats. Target: at least 0.95x its steps/s.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
#: the last commit before rules per lattice (the commit "Rules per lattice ..." is its child)
BASE = "afcca71^"
ENV_ID = "seg_env/VibratoryMixing-v1"
N = 16
TARGET_PER_LATTICE = 1.1
TARGET_VS_BEFORE = 0.95

#: timed in a subprocess, in the tree given as its first argument: N = 16 shared rules
STEPS_PER_S = """
import sys, time
sys.path.insert(0, sys.argv[1])
import numba, numpy as np, gymnasium as gym
import seg_env
assert seg_env.__file__.startswith(sys.argv[1]), seg_env.__file__
numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
env_id, n, steps = sys.argv[3], int(sys.argv[4]), int(sys.argv[2])
envs = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")
envs.reset(seed=0)
actions = np.random.default_rng(0).uniform(-1, 1, (steps, n, 5)).astype(np.float32)
for a in actions[:20]:
    envs.step(a)
t0 = time.perf_counter()
for a in actions:
    envs.step(a)
print(len(actions) * n / (time.perf_counter() - t0))
"""


def per_substep(envs, actions: np.ndarray) -> tuple[float, int]:
    """Seconds over ``actions``, and the sub-steps they took (summed over the lattices)."""
    beds = envs.unwrapped.beds
    substeps = 0
    t0 = time.perf_counter()
    for a in actions:
        envs.step(a)
        substeps += int(beds.stats[:, 0].sum())
    return time.perf_counter() - t0, max(substeps, 1)


#: the rule sets spread over the lattices (lattice i has set i % 4); under shared rules every
#: lattice has one of them
RULE_SETS = [
    ({"restitution": 0.3, "friction": 0.0, "angle_of_repose": 18.0}, {"edge_ratio": 0.2}),
    ({"restitution": 0.45, "friction": 0.1, "angle_of_repose": 23.0}, {"edge_ratio": 0.35}),
    ({"restitution": 0.6, "friction": 0.2, "angle_of_repose": 28.0}, {"edge_ratio": 0.5}),
    ({"restitution": 0.7, "friction": 0.05, "angle_of_repose": 33.0}, {"edge_ratio": 0.65}),
]


def per_lattice_table(steps: int, repeats: int) -> None:
    """Time per sub-step with the four rule sets spread over the lattices, against the same
    four sets each shared by all lattices (pooled: their total time over their total
    sub-steps), so that both sides step the same mix of dynamics; and, for reference, the
    scenario's own rules shared."""
    import gymnasium as gym
    import numba

    import seg_env  # noqa: F401

    def make(sets: list[int] | None):
        envs = gym.make_vec(ENV_ID, num_envs=N, vectorization_mode="vector_entry_point")
        for i, k in enumerate(sets or []):
            envs.unwrapped.set_rules(i, *RULE_SETS[k])
        return envs

    rng = np.random.default_rng(1)
    actions = rng.uniform(-1, 1, (steps, N, 5)).astype(np.float32)
    own = make([i % len(RULE_SETS) for i in range(N)])
    shared = [make([k] * N) for k in range(len(RULE_SETS))]
    nominal = make(None)
    every = [own, *shared, nominal]
    for envs in every:
        envs.reset(seed=0)
        per_substep(envs, actions[:20])
    print(f"| rules (N = {N}, `rigid`) | threads | µs per sub-step | / shared | target |\n"
          "| --- | ---: | ---: | ---: | --- |")  # fmt: skip
    for threads in sorted({1, min(2, numba.config.NUMBA_NUM_THREADS)}):
        numba.set_num_threads(threads)
        ratios, own_t, shared_t, nominal_t = [], [], [], []
        for _ in range(repeats):
            measured = []
            for envs in every:
                envs.reset(seed=0)
                measured.append(per_substep(envs, actions))
            (t_own, n_own), *pooled, (t_nom, n_nom) = measured
            per_shared = sum(t for t, _ in pooled) / sum(n for _, n in pooled)
            ratios.append((t_own / n_own) / per_shared)
            own_t.append(t_own / n_own)
            shared_t.append(per_shared)
            nominal_t.append(t_nom / n_nom)
        target = f"<= {TARGET_PER_LATTICE}x" if threads == 1 else "(see below)"
        print(f"| the 4 sets, each shared by all | {threads} | {np.median(shared_t) * 1e6:.2f} "
              "| 1.00x | |")  # fmt: skip
        print(f"| the 4 sets, one per lattice | {threads} | {np.median(own_t) * 1e6:.2f} | "
              f"{np.median(ratios):.2f}x | {target} |")  # fmt: skip
        print(f"| the scenario's rules, shared | {threads} | {np.median(nominal_t) * 1e6:.2f}"
              " | | |")  # fmt: skip
    print(
        f"medians of {repeats} interleaved repeats on the same actions. The batch kernel "
        "reads every rule from its per-lattice arrays under shared rules too, so both rows "
        "run one kernel: what the ratio measures is stepping a mix of rules at once against "
        "stepping each alone. The target is on one thread, where a step's time is its "
        "lattices' sum; on two threads a step also waits for the thread whose lattices took "
        "the most sub-steps, which rules that differ make uneven.\n"
    )


def rate_in(tree: Path, steps: int) -> float:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    out = subprocess.run([sys.executable, "-c", STEPS_PER_S, str(tree), str(steps), ENV_ID,
                          str(N)],
                         capture_output=True, text=True, env=env, cwd=tree, check=True)  # fmt: skip
    return float(out.stdout.split()[-1])


def before_table(steps: int, repeats: int) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        old = Path(tmp) / "before"
        made = subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(old),
                               BASE], capture_output=True, text=True)  # fmt: skip
        if made.returncode != 0:
            print(f"(the comparison with {BASE} needs the git history: {made.stderr.strip()})")
            return
        try:
            rate_in(old, 20)  # compile both once
            rate_in(ROOT, 20)
            rates: dict[str, list[float]] = {"before": [], "now": []}
            for _ in range(repeats):
                rates["before"].append(rate_in(old, steps))
                rates["now"].append(rate_in(ROOT, steps))
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(old)],
                           capture_output=True)  # fmt: skip
    ratio = float(np.median(np.divide(rates["now"], rates["before"])))
    print(f"| shared rules, N = {N} | steps/s | / before |\n| --- | ---: | ---: |")
    print(f"| before rules per lattice ({BASE}) | {np.median(rates['before']):.0f} | 1.00x |")
    print(f"| now | {np.median(rates['now']):.0f} | {ratio:.2f}x |")
    print(
        f"target: now at least {TARGET_VS_BEFORE}x before (medians of {repeats} interleaved "
        "repeats, each in a subprocess)"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=300, help="vector steps per measure")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    per_lattice_table(args.steps, args.repeats)
    before_table(args.steps, args.repeats)


if __name__ == "__main__":
    main()
