"""Engine speed on the paper's default scene (`make bench`).

Prints, measured in this one run on one core: cycles/s of `Simulation.run_cycle` on
`fig14_medium` with its wall-friction profile, sub-steps per cycle, ns per particle-sub-step,
the same figures for a bare numba kernel that only reads every cell and its six neighbours for
the same number of sub-steps, and the ratio of the two; the cycles/s of the first release's
fall (the frozen copy `benchmarks/frozen/kernels_first_release.py`, rigid, `fall_jitter` 0.01)
on the same bed, and today's default against it, on `fig14_medium` and `fig15_large`; the
same for the paper's synchronous update; a cycle as run against the same cycle with its
state repeated so that its branches are learnt (:func:`learnt_branches`), and the ratio to
the first release less what the repeats save (an estimate). Rounds are interleaved; medians.
Then the cold start: a fresh process with an empty numba cache building `Simulation(...)` and
running its first cycle; and a cycle of `fig14_medium` sub-step by sub-step
(:func:`cycle_anatomy`), with how often the bed falls back from the lift as one block, and
the share of the time that the first sub-steps take.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
from numba import njit

from seg_env import Simulation, load_scenario
from seg_env.engine.args import kernel_args
from seg_env.engine.cycle import queues, substep_any, tap_cycle
from seg_env.engine.lift import even_lift, lift_bed
from seg_env.engine.state import Workspace

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "frozen"))
import kernels_first_release  # noqa: E402

TARGET_CYCLES_PER_S = 3000  # per core; the aim is 5000
TARGET_RATIO = 3.0  # engine time / bare-kernel time; the aim is 1.5
TARGET_COLD_S = 30.0
TARGET_VS_FIRST_RELEASE = 0.8  # today's default fall / the first release's, cycles/s
GOAL_VS_FIRST_RELEASE = 2.5  # the speed goal, on fig14_medium and fig15_large


@njit(cache=True)
def bare_neighbour_reads(owner: np.ndarray, substeps: int) -> int:
    """Read every inner cell and its six neighbours, ``substeps`` times (the floor of cost)."""
    height, width = owner.shape
    total = 0
    for _ in range(substeps):
        for r in range(1, height - 1):
            par = r & 1
            for c in range(1, width - 1):
                n = owner[r, c] >= 0
                n += owner[r, c + 1] >= 0
                n += owner[r, c - 1] >= 0
                n += owner[r + 1, c + par] >= 0
                n += owner[r + 1, c - 1 + par] >= 0
                n += owner[r - 1, c + par] >= 0
                n += owner[r - 1, c - 1 + par] >= 0
                total += n
        owner[1, 1] = owner[1, 1]  # keep the array live between passes
    return total


class FirstReleaseFall:
    """The first release's fall (the frozen kernels: rigid, ``fall_jitter`` 0.01) stepping a copy
    of a simulation's bed with the scenario's lift profile."""

    def __init__(self, sim: Simulation) -> None:
        self.state = sim.state.copy()
        self.work = Workspace(sim.scenario, self.state)
        self.lift = sim.default_lift()
        self.dyn = sim.scenario.dynamics

    def run(self, cycles: int) -> None:
        s, w, t, d = self.state, self.work, self.work.tables, self.dyn
        for _ in range(cycles):
            kernels_first_release.tap_cycle(
                s.owner, w.stamp, s.counters, s.centre, s.kind, s.vdir, s.speed, s.rng, t.cells,
                t.ncells, t.lead, t.nlead, t.trail, t.ntrail, t.extent, t.mass, d.restitution,
                d.friction, d.max_speed, kernels_first_release.FALL_RIGID, 0.01, d.quiet_substeps,
                d.max_substeps, self.lift, w.active, w.move, w.awake, w.order, w.flags,
            )  # fmt: skip


def measure(cycles: int, rounds: int, seed: int, fall: str | None = None,
            name: str = "fig14_medium") -> dict:  # fmt: skip
    scenario = load_scenario(name)
    if fall is not None:
        scenario = dataclasses.replace(
            scenario, dynamics=dataclasses.replace(scenario.dynamics, fall=fall)
        )
    sim = Simulation(scenario, seed=seed)
    old = FirstReleaseFall(sim)
    sim.run(20)  # warm-up: compiled kernels, an excited bed
    old.run(20)
    bare_neighbour_reads(sim.state.owner.copy(), 1)
    n_particles = sim.state.kind.shape[0]
    sim_times, bare_times, old_times, substeps = [], [], [], []
    for _ in range(rounds):
        start = sim.state.counters[2]
        t0 = time.perf_counter()
        sim.run(cycles)
        sim_times.append(time.perf_counter() - t0)
        n = int(sim.state.counters[2] - start)
        substeps.append(n)
        grid = sim.state.owner.copy()
        t0 = time.perf_counter()
        bare_neighbour_reads(grid, n)
        bare_times.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        old.run(cycles)
        old_times.append(time.perf_counter() - t0)
    ratios = [a / b for a, b in zip(sim_times, bare_times, strict=True)]
    vs_old = [b / a for a, b in zip(sim_times, old_times, strict=True)]
    sim_t = statistics.median(sim_times)
    bare_t = statistics.median(bare_times)
    n_sub = statistics.median(substeps)
    return {
        "particles": n_particles,
        "cycles_per_s": cycles / sim_t,
        "first_release_cycles_per_s": cycles / statistics.median(old_times),
        "vs_first_release": statistics.median(vs_old),
        "substeps_per_cycle": n_sub / cycles,
        "ns_per_particle_substep": sim_t / (n_sub * n_particles) * 1e9,
        "bare_ns_per_particle_substep": bare_t / (n_sub * n_particles) * 1e9,
        "ratio": statistics.median(ratios),
    }


def successive_states(n_states: int) -> tuple[Simulation, list[dict], np.ndarray, tuple]:
    """A simulation of ``fig14_medium`` after 20 cycles, the states after each of its next
    ``n_states`` cycles, its lift profile and the kernels' arguments on its live arrays."""
    sim = Simulation("fig14_medium", seed=0)
    sim.run(20)
    states = []
    for _ in range(n_states):
        sim.run_cycle()
        states.append(sim.get_state())
    work = sim._work  # noqa: SLF001 (the kernels' scratch of this simulation)
    args = kernel_args(sim.state, work, work.tables, sim.scenario.dynamics)
    return sim, states, sim.default_lift(), args


def cycle_anatomy(n_states: int = 40, repeats: int = 3) -> tuple[list[tuple], tuple]:
    """A cycle of ``fig14_medium`` (its wall-friction profile) sub-step by sub-step, from
    ``n_states`` successive states of a run: per sub-step index, how many of the cycles reach
    it, the mean awake, active and moved particles, and the time of the cycle cut off after
    that many sub-steps (``max_substeps``), so that successive differences are each
    sub-step's cost (index 0: the lift and the call alone). Rows: ``(k, reached, awake,
    active, moved, us)``. Then the falls back from the lift: ``(states, blocks, near, lifts,
    others, by_intruder, share, share_all)``: the cycles whose first sub-step moved every
    particle two rows straight down (the bed falling as one block); those in which it moved
    every particle, most of them so (``near``), with their even lifts (least, most); the mean
    number in those that moved otherwise (a diagonal step, a roll), and the fraction of these
    that are intruders or have their centre within 4 rows and 4 columns of an intruder's; and
    the share of all the cycles' time that the first sub-steps of the ``near`` cycles take, and
    that all first sub-steps take."""
    sim, states, lift, (lat, tab, prm, scr) = successive_states(n_states)
    owner, counters, centre, kind, vdir, speed, rng = lat
    heads, tails, woken = queues(owner, tab)
    seen: dict[int, list[tuple[int, int, int]]] = {}
    block = np.zeros(n_states, bool)
    near = np.zeros(n_states, bool)
    others = np.zeros(n_states, int)
    by_intruder = np.zeros(n_states, int)  # of the others: intruders, or within 4 cells of one
    lifts: set[tuple[int, int]] = set()  # the even lifts (least, most) of the near cycles
    intruders = np.flatnonzero(tab[1][kind] > 1)
    for i, state in enumerate(states):  # the counts, a sub-step at a time
        sim.set_state(state)
        rows = np.empty_like(lift)
        even_lift(lift, rng, rows)
        lift_bed(owner, centre, kind, vdir, speed, tab[0], tab[1], tab[6], rows, scr[4])
        scr[3][:] = 1
        lifted = centre.copy()
        quiet, k = 0, 0
        while k < prm[5]:
            counters[1] += 1
            awake = int(scr[3].sum())
            n_active, n_moved = substep_any(lat, tab, prm, scr, counters[1], heads, tails, woken)
            if k == 0:
                placed = lifted[:, 0] >= 0
                down2 = np.all(centre == lifted - (2, 0), axis=1)[placed]
                block[i] = bool(down2.all())
                near[i] = bool(np.any(centre != lifted, axis=1)[placed].all())
                odd = np.flatnonzero(placed)[~down2]
                others[i] = odd.size
                gap = np.abs(lifted[odd, None, :] - lifted[None, intruders, :]).max(axis=2)
                by_intruder[i] = int((gap <= 4).any(axis=1).sum())
                if near[i]:
                    lifts.add((int(rows.min()), int(rows.max())))
            k += 1
            seen.setdefault(k, []).append((awake, n_active, n_moved))
            if n_active == 0:
                break
            quiet = quiet + 1 if n_moved == 0 else 0
            if quiet >= prm[4]:
                break

    def cut_off(k: int) -> np.ndarray:
        """The cut-off cycle's CPU time (µs) per state: the least of the repeats."""
        capped = (*prm[:5], k, *prm[6:])
        best = np.full(len(states), np.inf)
        for _ in range(repeats):
            for i, state in enumerate(states):
                sim.set_state(state)
                t0 = time.thread_time()
                tap_cycle(lift, lat, tab, capped, scr)
                best[i] = min(best[i], time.thread_time() - t0)
        return best * 1e6

    cut_off(1)  # warm
    times = {0: cut_off(0)}
    out = [(0, len(states), 0.0, 0.0, 0.0, float(times[0].mean()))]
    for k in sorted(seen):
        a, n, m = np.mean(seen[k], axis=0)
        times[k] = cut_off(k)
        out.append((k, len(seen[k]), a, n, m, float(times[k].mean())))
    first = times[1] - times[0]
    whole = times[max(seen)]
    falls = (n_states, int(block.sum()), int(near.sum()), sorted(lifts),
             float(others[near].mean()) if near.any() else 0.0,
             float(by_intruder[near].sum() / max(others[near].sum(), 1)),
             float(first[near].sum() / whole.sum()), float(first.sum() / whole.sum()))  # fmt: skip
    return out, falls


def learnt_branches(n_states: int = 40, repeats: int = 5) -> tuple[float, float]:
    """The mean CPU time (µs) of a cycle of ``fig14_medium`` from each of ``n_states``
    successive states of a run: as run (every state once per pass, the least of ``repeats``
    passes) and repeated (every state ``repeats`` times in a row, the least). Both run the
    same instructions, each cycle after its state was copied in; a state run again finds the
    core's predictors (of branches above all) trained on it, so the gap estimates what
    mispredictions cost a cycle. An estimate, not a bound: the repeats may also train other
    parts of the core, and need not remove every misprediction."""
    sim, states, lift, args = successive_states(n_states)

    def once(state: dict) -> float:
        sim.set_state(state)
        t0 = time.thread_time()
        tap_cycle(lift, *args)
        return time.thread_time() - t0

    once(states[0])  # warm
    as_run = np.full(n_states, np.inf)
    for _ in range(repeats):
        for i, state in enumerate(states):
            as_run[i] = min(as_run[i], once(state))
    learnt = np.array([min(once(state) for _ in range(repeats)) for state in states])
    return float(as_run.mean()) * 1e6, float(learnt.mean()) * 1e6


def print_anatomy(rows: list[tuple], falls: tuple, repeats: int = 3) -> None:
    print(
        f"\nA cycle of fig14_medium sub-step by sub-step ({rows[0][1]} successive states, the "
        "cycle cut off after k sub-steps; µs: the cut-off cycle's CPU time, the least of "
        f"{repeats} repeats per state, the mean over the states):\n"
    )
    print("| sub-step k | cycles reaching it | awake | active | moved | µs up to k | µs of k |")
    print("| ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    previous = None
    for k, reached, awake, active, moved, us in rows:
        step = "" if previous is None else f"{us - previous:.1f}"
        label = "0 (the lift)" if k == 0 else str(k)
        print(f"| {label} | {reached} | {awake:.0f} | {active:.0f} | {moved:.0f} | {us:.1f} | "
              f"{step} |")  # fmt: skip
        previous = us
    n_states, blocks, near, lifts, others, by_intruder, share, share_all = falls
    print(
        f"\nThe fall back from the lift: in {blocks} of the {n_states} cycles the first "
        f"sub-step moved every particle two rows straight down (the bed falling as one block). "
        f"In {near} (lifted {', '.join(f'({a}, {b})' for a, b in lifts)} rows, least and most) "
        f"it moved every particle, a mean {others:.1f} of them otherwise (a diagonal step, a "
        f"roll), {by_intruder:.0%} of these intruders or within 4 rows and columns of one. "
        f"The first sub-steps of those {near} cycles take {share:.0%} of the {n_states} "
        f"cycles' time, and all first sub-steps {share_all:.0%}."
    )


def cold_start() -> float:
    code = (
        "import time; t=time.perf_counter(); from seg_env import Simulation; "
        "s=Simulation('fig14_medium', seed=0); s.run_cycle(); print(time.perf_counter()-t)"
    )
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        out = subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
        )
    return float(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--cycles", type=int, default=300, help="cycles per round")
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--no-cold", action="store_true", help="skip the cold-start run")
    args = parser.parse_args()
    m = measure(args.cycles, args.rounds, seed=0)
    rows = [
        ("engine cycles/s (fig14_medium, 1 core)", f"{m['cycles_per_s']:.0f}",
         f">= {TARGET_CYCLES_PER_S}"),
        ("sub-steps per cycle", f"{m['substeps_per_cycle']:.1f}", ""),
        ("engine ns per particle-sub-step", f"{m['ns_per_particle_substep']:.1f}", ""),
        ("bare 7-cell read ns per particle-sub-step", f"{m['bare_ns_per_particle_substep']:.1f}",
         ""),
        ("engine / bare kernel", f"{m['ratio']:.2f}x", f"<= {TARGET_RATIO}x"),
        ("the first release's fall (frozen copy): cycles/s",
         f"{m['first_release_cycles_per_s']:.0f}", ""),
        ("today's default / the first release's, cycles/s", f"{m['vs_first_release']:.3f}x",
         f">= {TARGET_VS_FIRST_RELEASE}x; goal >= {GOAL_VS_FIRST_RELEASE}x"),
    ]  # fmt: skip
    large = measure(args.cycles, args.rounds, seed=0, name="fig15_large")
    rows += [
        ("fig15_large: engine cycles/s", f"{large['cycles_per_s']:.0f}", ""),
        ("fig15_large: today's default / the first release's", f"{large['vs_first_release']:.3f}x",
         f"goal >= {GOAL_VS_FIRST_RELEASE}x"),
    ]  # fmt: skip
    sync = measure(args.cycles, args.rounds, seed=0, fall="synchronous")
    rows += [
        ("the paper's synchronous update: cycles/s", f"{sync['cycles_per_s']:.0f}", ""),
        ("the synchronous update: sub-steps per cycle", f"{sync['substeps_per_cycle']:.1f}", ""),
        ("the synchronous update: engine / bare kernel", f"{sync['ratio']:.2f}x", ""),
    ]
    as_run, learnt = learnt_branches()
    # what the repeats save, taken off today's cycle as timed above (its Python included)
    saved_s = (as_run - learnt) * 1e-6
    estimate = (1 / m["first_release_cycles_per_s"]) / (1 / m["cycles_per_s"] - saved_s)
    rows += [
        ("fig14_medium: a cycle as run, µs (40 states, each once per pass, least of 5)",
         f"{as_run:.1f}", ""),
        ("the same cycles, each state 5 times in a row (its branches learnt), µs",
         f"{learnt:.1f}", ""),
        ("today's default / the first release's, less what the repeats save (estimate)",
         f"{estimate:.2f}x", f"goal >= {GOAL_VS_FIRST_RELEASE}x"),
    ]  # fmt: skip
    if not args.no_cold:
        rows.append(("cold start: Simulation + first cycle, empty cache (s)",
                     f"{cold_start():.1f}", f"<= {TARGET_COLD_S:.0f}"))  # fmt: skip
    print("| measure | value | target |\n| --- | ---: | --- |")
    for name, value, target in rows:
        print(f"| {name} | {value} | {target} |")
    print_anatomy(*cycle_anatomy())


if __name__ == "__main__":
    main()
