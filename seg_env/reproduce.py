"""`seg-env reproduce`: the paper's Figs 11, 12, 14, 15 and 16 beside the model's results.

Every number in the written document comes from the runs made here, over fixed seed sets
(seeds 0 .. N-1 of each scenario). Runs that never reach segregation are censored at the cycle
cap and reported as such ("> cap" and a count), never dropped.
"""

from __future__ import annotations

import dataclasses
import statistics
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from seg_env import metrics, render
from seg_env.engine import Simulation
from seg_env.scenario import Scenario, load_scenario

FIGURES = ("fig11", "fig12", "fig14", "fig15", "fig16")
#: The calibrated dynamics (docs/model.md, "Calibration"): every run here uses them.
CALIBRATED = {"fall": "rigid", "fall_jitter": 0.05}


def calibrated(name: str) -> Scenario:
    """A bundled scenario with the calibrated dynamics."""
    scenario = load_scenario(name)
    return dataclasses.replace(
        scenario, dynamics=dataclasses.replace(scenario.dynamics, **CALIBRATED)
    )


@dataclass
class Run:
    """One recorded run: T_first / T_all (None: not reached by the cap) and the last bed."""

    seed: int
    t_first: int | None
    t_all: int | None
    heap: float  # rows: mean surface of the middle third minus that of the outer thirds
    final: dict


def heap_height(snapshot: dict) -> float:
    """Mean free-surface height of the middle third of the columns minus the outer thirds'."""
    surface = metrics.surface_height(snapshot).astype(float)
    third = surface.size // 3
    middle = surface[third : surface.size - third].mean()
    outer = np.concatenate([surface[:third], surface[surface.size - third :]]).mean()
    return float(middle - outer)


def run_until(scenario: Scenario, seed: int, cycles: int, stop_at_t_all: bool) -> Run:
    """Run up to ``cycles`` cycles of the scenario's profile, timing T_first and T_all; the
    heap is averaged over the last quarter of the cycles run."""
    sim = Simulation(scenario, seed=seed)
    t_first = t_all = None
    heaps = []
    for k in range(1, cycles + 1):
        sim.run_cycle()
        snap = sim.snapshot()
        top = metrics.intruders_at_surface(snap)
        if t_first is None and top.any():
            t_first = k
        if t_all is None and top.size and top.all():
            t_all = k
            if stop_at_t_all:
                break
        if k > cycles * 3 // 4:
            heaps.append(heap_height(snap))
    heap = float(np.mean(heaps)) if heaps else float("nan")
    return Run(seed, t_first, t_all, heap, sim.snapshot())


def median_censored(times: list[int | None], cap: int) -> str:
    """The median with censored runs counted as later than every reached one."""
    values = sorted(t if t is not None else np.inf for t in times)
    m = statistics.median(values)
    return f"> {cap}" if not np.isfinite(m) else f"{m:g}"


def describe_times(times: list[int | None], cap: int) -> str:
    censored = sum(t is None for t in times)
    shown = ", ".join(f"> {cap}" if t is None else str(t) for t in times)
    return f"median {median_censored(times, cap)} ({censored} of {len(times)} censored; {shown})"


def save_frame(snapshot: dict, path: Path) -> str:
    occupied = np.nonzero(np.asarray(snapshot["species"])[1:-1, 1:-1] > 0)[0]
    rows = min(snapshot["species"].shape[0], int(occupied.max()) + 7) if occupied.size else None
    render.write_png(path, render.frame(snapshot, scale=4, rows=rows))
    return path.name


def fig11(seeds: int, images: Path) -> str:
    lines = ["## Fig 11: piles of small, medium and large particles", "",
             "Paper: the small particles pack densely; piles of medium and large particles are "
             "partly packed, with voids between particles.", "",
             "| pile | packing fraction (mean over seeds) | per seed |",
             "| --- | ---: | --- |"]  # fmt: skip
    packing = {}
    pictures = []
    for name in ("pile_small", "pile_medium", "pile_large"):
        values = []
        for seed in range(seeds):
            snap = Simulation(calibrated(name), seed=seed).snapshot()
            values.append(metrics.packing_fraction(snap))
            if seed == 0:
                pictures.append(save_frame(snap, images / f"fig11_{name}.png"))
        packing[name] = float(np.mean(values))
        lines.append(f"| `{name}` | {packing[name]:.3f} | "
                     f"{', '.join(f'{v:.3f}' for v in values)} |")  # fmt: skip
    ok = packing["pile_small"] > max(packing["pile_medium"], packing["pile_large"])
    lines += ["", f"Ours: {'the same order' if ok else 'a different order'} "
              f"(small {packing['pile_small']:.2f}, medium {packing['pile_medium']:.2f}, large "
              f"{packing['pile_large']:.2f}).", ""]  # fmt: skip
    lines += [" ".join(f"![{p}](images/{p})" for p in pictures), ""]
    return "\n".join(lines)


def fig12(seeds: int, cycles: int, images: Path) -> str:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scenario = calibrated("fig12_no_friction")
    heights = []
    picture = ""
    for seed in range(seeds):
        sim = Simulation(scenario, seed=seed)
        sim.run(cycles)
        snap = sim.snapshot()
        z = metrics.centre_heights(snap)[metrics.intruder_ids(snap)]
        heights += list(z / metrics.bed_height(snap))
        if seed == 0:
            picture = save_frame(snap, images / "fig12_final.png")
    heights = np.array(heights)
    bottom = float(np.mean(heights < 1 / 3))
    top = float(np.mean(heights > 2 / 3))
    fig, ax = plt.subplots(figsize=(6, 3.2))
    ax.hist(heights, bins=20, range=(0, 1.6), color="tab:red")
    ax.set_xlabel("intruder centre height / bed height")
    ax.set_ylabel("intruders")
    ax.set_title(f"fig12_no_friction after {cycles} cycles, {seeds} seeds", fontsize=9)
    fig.tight_layout()
    fig.savefig(images / "fig12_histogram.png", dpi=100)
    plt.close(fig)
    two = bottom >= 0.1 and top >= 0.1
    return "\n".join([
        "## Fig 12: no wall friction (uniform h = 4)", "",
        "Paper: the medium particles split into a group that rises to the surface and a group "
        "that stays at the bottom.", "",
        f"Ours, after {cycles} cycles over {seeds} seeds ({heights.size} intruders): "
        f"{bottom:.0%} in the bottom third of the bed, {top:.0%} in the top third; "
        f"{'two groups' if two else 'no group stays at the bottom: not reproduced'}.", "",
        f"![histogram](images/fig12_histogram.png) ![final bed](images/{picture})", "",
    ])  # fmt: skip


def fig14_15(name: str, figure: str, seeds: int, cycles: int, images: Path) -> tuple[str, list]:
    scenario = calibrated(name)
    runs = [run_until(scenario, s, cycles, stop_at_t_all=False) for s in range(seeds)]
    uniform = scenario.with_profile(shape="uniform")
    flat = [run_until(uniform, s, cycles, stop_at_t_all=False) for s in range(seeds)]
    picture = save_frame(runs[0].final, images / f"{figure}_final.png")
    t_all = [r.t_all for r in runs]
    heap = np.mean([r.heap for r in runs])
    heap_flat = np.mean([r.heap for r in flat])
    values = sorted(t if t is not None else np.inf for t in t_all)
    near = 20 <= statistics.median(values) <= 80
    verdict = "within" if near else "not within"
    text = "\n".join([
        f"## {figure.capitalize()}: `{name}` with wall friction (h = 3 at the centre)", "",
        "Paper: all intruders are at the surface by about 40 cycles; a heap of small particles "
        "forms in the centre; the risen intruders then move toward the walls.", "",
        f"- T_first: {describe_times([r.t_first for r in runs], cycles)}",
        f"- T_all: {describe_times(t_all, cycles)}: {verdict} a factor of two of the paper's 40",
        f"- heap (middle third minus outer thirds, rows, last quarter of {cycles} cycles): "
        f"{heap:.1f} with wall friction, {heap_flat:.1f} with a uniform lift",
        "", f"![final bed, seed 0](images/{picture})", "",
    ])  # fmt: skip
    return text, t_all


def fig16(seeds: int, cycles: int, images: Path) -> str:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lines = ["## Fig 16: segregation time against lift amplitude", "",
             "Paper: the time to segregation falls as the amplitude and the size ratio grow.", "",
             "| h | medium T_all | large T_all |", "| ---: | --- | --- |"]  # fmt: skip
    fig, ax = plt.subplots(figsize=(6, 3.5))
    medians = {}
    for k, name in enumerate(("fig14_medium", "fig15_large")):
        xs, mids, lows, highs = [], [], [], []
        for h in range(1, 6):
            sc = calibrated(name).with_profile(amplitude=h)
            times = [run_until(sc, s, cycles, stop_at_t_all=True).t_all for s in range(seeds)]
            values = np.array([t if t is not None else cycles for t in times], float)
            xs.append(h + (k - 0.5) * 0.1)
            mids.append(np.median(values))
            lows.append(np.percentile(values, 25))
            highs.append(np.percentile(values, 75))
            medians[(name, h)] = describe_times(times, cycles)
        ax.errorbar(xs, mids, yerr=[np.subtract(mids, lows), np.subtract(highs, mids)],
                    marker="o", capsize=3, label=name)  # fmt: skip
    for h in range(1, 6):
        lines.append(f"| {h} | {medians[('fig14_medium', h)]} | {medians[('fig15_large', h)]} |")
    ax.set_xlabel("lift amplitude h (rows at the centre)")
    ax.set_ylabel("T_all (median, IQR; capped)")
    ax.set_title(f"{seeds} seeds, cap {cycles} cycles", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(images / "fig16.png", dpi=100)
    plt.close(fig)
    lines += ["", "![fig16](images/fig16.png)", ""]
    return "\n".join(lines)


def reproduce(figures: list[str], seeds: int, cycles: int, out: Path) -> Path:
    """Run the figures' experiments and write ``out/reproduction.md`` with its pictures."""
    images = out / "images"
    images.mkdir(parents=True, exist_ok=True)
    which = "all" if list(figures) == list(FIGURES) else " ".join(figures)
    parts = ["# Reproduction of the paper's figures", "",
             f"Written by `seg-env reproduce {which} --seeds {seeds} "
             f"--max-cycles {cycles}`; every number below comes from that command. All runs "
             f"use the calibrated dynamics `{CALIBRATED}` (docs/model.md, Calibration). Seeds "
             f"0..{seeds - 1} of each scenario; runs that never reach segregation are censored "
             f"at {cycles} cycles (\"> {cycles}\").", ""]  # fmt: skip
    if "fig11" in figures:
        parts.append(fig11(seeds, images))
    if "fig12" in figures:
        parts.append(fig12(seeds, cycles, images))
    both = {}
    for fig, name in (("fig14", "fig14_medium"), ("fig15", "fig15_large")):
        if fig in figures:
            text, both[name] = fig14_15(name, fig, seeds, cycles, images)
            parts.append(text)
    if len(both) == 2:
        m = median_censored(both["fig14_medium"], cycles)
        g = median_censored(both["fig15_large"], cycles)
        parts += [f"Large against medium: median T_all {g} against {m}.", ""]
    if "fig16" in figures:
        parts.append(fig16(seeds, cycles, images))
    path = out / "reproduction.md"
    path.write_text("\n".join(parts))
    return path
