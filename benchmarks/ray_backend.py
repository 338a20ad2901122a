"""The Ray backend against the local one (`make bench`), measured in one run.

A 64-task benchmark: each task is the `uniform` schedule on 8 seeds of VibratoryMixing-v1 in
one native vector env, 200 cycles (8 lattices x 200 cycles), one thread per task. It runs on
the local backend (this process), then on a local Ray instance (loopback only) with 1 and
with 2 workers, each ``--repeats`` times (the median wall time is reported). Each instance's
start-up (ray.init, then one small task per worker: the workers' imports and numba's cache)
is timed apart from the 64 tasks. Ray's steady-state overhead per task is its extra
worker-seconds per task outside the tasks themselves: ``(workers * wall_ray - the tasks'
own seconds) / 64`` (each task timed inside its worker), against the target of 10 % of a
local task; the tasks' own time against the local run is reported apart (two tasks at once
on a 2-core machine run slower than one, Ray or not). The files of each run must equal the
local run's.
"""

from __future__ import annotations

import argparse
import filecmp
import statistics
import tempfile
import time
from pathlib import Path

from seg_env import backend
from seg_env.agents.cli import policy_task, run_benchmark
from seg_env.backend import Backend, chunks, run_tasks

ENV_ID = "seg_env/VibratoryMixing-v1"
TARGET_OVERHEAD = 0.10  # of a task's local time


def timed_task(*args: object) -> tuple[list, float]:
    """:func:`policy_task`, and the seconds it took inside its process."""
    t0 = time.perf_counter()
    episodes = policy_task(*args)  # type: ignore[arg-type]
    return episodes, time.perf_counter() - t0


def median_wall(run: object, repeats: int) -> float:
    """The median wall time of ``repeats`` calls of ``run``."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        run()  # type: ignore[operator]
        times.append(time.perf_counter() - t0)
    return float(statistics.median(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--tasks", type=int, default=64)
    parser.add_argument("--cycles", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=3, help="runs of each; medians reported")
    args = parser.parse_args()
    seeds = list(range(10_000, 10_000 + 8 * args.tasks))
    tasks = [("uniform", ENV_ID, chunk, args.cycles) for chunk in chunks(seeds)]
    out = Path(tempfile.mkdtemp(prefix="seg_env_bench_ray_"))
    run_benchmark(ENV_ID, ["uniform"], seeds[:2], 2, out / "warm")  # imports, kernels, plots
    local_results: list = []
    local = median_wall(lambda: local_results.append(run_tasks(policy_task, tasks)),
                        args.repeats)  # fmt: skip
    per_task = local / args.tasks
    print(f"Ray against the local backend: {args.tasks} tasks of 8 lattices x {args.cycles} "
          f"cycles ({ENV_ID}), one thread per task, measured in one run (wall: the median of "
          f"{args.repeats} runs of the tasks; the files of one whole benchmark "
          "compared)\n")  # fmt: skip
    print("| backend | start-up (s) | wall (s) | tasks/s | Ray's overhead per task (ms) "
          "| overhead / local task | the tasks' own time against local | same files |")  # fmt: skip
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | --- |")
    print(f"| local | — | {local:.1f} | {args.tasks / local:.2f} | — | — | — | — |")
    run_benchmark(ENV_ID, ["uniform"], seeds, args.cycles, out / "local")
    worst = 0.0
    for workers in (1, 2):
        on = Backend("ray", num_cpus=workers)
        t0 = time.perf_counter()
        backend.connect(on)
        run_tasks(policy_task, [("uniform", ENV_ID, seeds[:2], 2)] * (2 * workers), on)
        start_up = time.perf_counter() - t0
        results: list = []
        wall = median_wall(lambda on=on, results=results: results.append(
            run_tasks(timed_task, tasks, on)), args.repeats)  # fmt: skip
        inside = statistics.median(sum(t for _, t in run) for run in results)
        folder = out / f"ray{workers}"
        run_benchmark(ENV_ID, ["uniform"], seeds, args.cycles, folder, on)
        backend.shutdown()
        overhead = (workers * wall - inside) / args.tasks  # worker-seconds outside the tasks
        slower = inside / local - 1  # the tasks themselves, run `workers` at a time
        worst = max(worst, overhead / per_task)
        same_files = filecmp.cmp(out / "local" / "episodes.csv", folder / "episodes.csv",
                                 shallow=False)  # fmt: skip
        same = same_files and [e for e, _ in results[0]] == local_results[0]
        print(f"| ray, {workers} worker{'s' if workers > 1 else ''} | {start_up:.1f} | "
              f"{wall:.1f} | {args.tasks / wall:.2f} | {overhead * 1000:+.0f} | "
              f"{overhead / per_task:+.1%} | {slower:+.1%} | "
              f"{'yes' if same else 'NO'} |")  # fmt: skip
    verdict = "met" if worst < TARGET_OVERHEAD else "NOT met"
    print(f"\nlocal task: {per_task * 1000:.0f} ms; steady-state overhead under "
          f"{TARGET_OVERHEAD:.0%} of it: {verdict} (worst {worst:+.1%})")  # fmt: skip


if __name__ == "__main__":
    main()
