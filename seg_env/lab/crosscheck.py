"""`seg-env crosscheck`: the CA and the DEM reference (`seg_env.lab.dem`) side by side on the same
scenarios and seeds, measured by the same functions of `seg_env.metrics` on their snapshots
(the DEM's discs rasterised onto the scenario's lattice) -> docs/crosscheck.md.

Each run is one (model, scenario, h, wall friction, seed); runs go to parallel processes. The
CA's wall friction is its scenario's lift profile (Fig 13), the DEM's the side walls' contact
friction; "without" is a uniform lift for the CA and frictionless walls for the DEM. Runs that
never have every intruder at the surface are censored at the cycle cap ("> cap").
"""

from __future__ import annotations

import dataclasses
import math
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from seg_env import metrics, progress
from seg_env.backend import LOCAL, Backend, run_tasks
from seg_env.lab import measures
from seg_env.lab.controls import centre_and_wall
from seg_env.lab.measures import two_groups
from seg_env.lab.plots import save_frame
from seg_env.lab.seeds import first_test_seeds
from seg_env.lab.stats import (
    median_censored,
    sooner,
)
from seg_env.scenario import FALL_MODES, Scenario, load_scenario

FIGURES = ("fig12", "fig14", "fig15", "fig16", "diffusion", "rebound", "profile", "rise", "trend")
MODELS = ("ca", "dem")
AMPLITUDES = (1, 2, 3, 4, 5)
#: bins of the convection picture: columns and rows of the container per arrow
ARROW_BINS = (11, 6)


@dataclass(frozen=True)
class RunSpec:
    """One run: a model on a scenario at centre lift ``h``, with or without wall friction."""

    model: str
    scenario: str
    h: int
    friction: bool
    seed: int
    cycles: int
    stop_at_t_all: bool


@dataclass
class RunResult:
    """What a run measured (heights in rows, angles in degrees, time per cycle in seconds)."""

    spec: RunSpec
    t_all: int | None
    heap: float  # growth of measures.centre_over_edges from cycle 0 to the last cycle
    flanks: tuple[float, float]  # measures.flank_angles of the last bed
    z_intruders: np.ndarray  # intruder centre heights / bed height, last bed
    lowest_quarter: np.ndarray  # share of intruder centres in the bed's lowest quarter, by cycle
    first: dict
    last: dict
    seconds_per_cycle: float


def make_model(spec: RunSpec) -> Any:
    """The CA's `Simulation` or the DEM's `DemSimulation` of the run, and the lift to apply."""
    scenario = load_scenario(spec.scenario)
    if spec.model == "ca":
        from seg_env.engine import Simulation

        shape = scenario.container.profile.shape if spec.friction else "uniform"
        scenario = scenario.with_profile(shape=shape, amplitude=spec.h)
        return Simulation(scenario, seed=spec.seed)
    from seg_env.lab.dem import DemSimulation

    return DemSimulation(scenario, seed=spec.seed, wall_friction=None if spec.friction else 0.0)


def step(model: Any, spec: RunSpec) -> None:
    """One cycle: the CA with its (profiled) lift, the DEM with the uniform tap of h rows."""
    if spec.model == "ca":
        model.run_cycle()
    else:
        model.run_cycle(spec.h)


def relative_heights(snapshot: dict) -> np.ndarray:
    """The intruders' centre heights over the bed height (0 at the floor, 1 at the top)."""
    ids = metrics.intruder_ids(snapshot)
    return metrics.centre_heights(snapshot)[ids] / max(metrics.bed_height(snapshot), 1.0)


def lowest_quarter_share(snapshot: dict) -> float:
    """The share of intruder centres in the bed's lowest quarter (the claims' item 6)."""
    return float(np.mean(relative_heights(snapshot) < 0.25))


def run(spec: RunSpec) -> RunResult:
    """Run ``spec`` and measure it (in a worker process). Runs without wall friction also
    record the lowest quarter's share at every cycle (Fig 12's bottom group)."""
    model = make_model(spec)
    first = model.snapshot()
    lowest = [lowest_quarter_share(first)] if not spec.friction else []
    t_all = None
    t0 = time.perf_counter()
    done = 0
    for k in range(1, spec.cycles + 1):
        step(model, spec)
        done = k
        if t_all is not None and spec.friction:
            continue
        snapshot = model.snapshot()
        if not spec.friction:
            lowest.append(lowest_quarter_share(snapshot))
        if t_all is None and metrics.intruders_at_surface(snapshot).all():
            t_all = k
            if spec.stop_at_t_all:
                break
    elapsed = time.perf_counter() - t0
    last = model.snapshot()
    z = relative_heights(last)
    return RunResult(
        spec=spec,
        t_all=t_all,
        heap=measures.centre_over_edges(last) - measures.centre_over_edges(first),
        flanks=measures.flank_angles(last),
        z_intruders=z,
        lowest_quarter=np.array(lowest, np.float32),
        first=first,
        last=last,
        seconds_per_cycle=elapsed / max(done, 1),
    )


def map_runs(fn: Any, specs: list, on: Backend, desc: str = "crosscheck runs") -> dict:
    """``{spec: fn(spec)}``, one task per spec on ``on`` (:func:`seg_env.backend.run_tasks`:
    local worker processes of one numba thread each, this process, or Ray; kept in the cache
    of the enclosing :func:`seg_env.cache.resumable`)."""
    return dict(zip(specs, run_tasks(fn, [(s,) for s in specs], on, desc=desc), strict=True))


def run_all(specs: list[RunSpec], on: Backend) -> dict[RunSpec, RunResult]:
    """Every run on ``on``, keyed by its spec."""
    return map_runs(run, specs, on)


def own(results: dict[RunSpec, RunResult], seeds: range,
        cycles: int) -> dict[RunSpec, RunResult]:  # fmt: skip
    """The runs of one section: its seeds and cycle cap (the trend's longer runs of the same
    scenario, lift and seeds are other runs)."""
    return {s: r for s, r in results.items() if s.seed in seeds and s.cycles == cycles}


def where(on: Backend) -> str:
    """Where the runs ran, in words, for the report's header."""
    if on.kind == "ray":
        return "on Ray"
    processes = on.num_cpus or 1
    return "in this process" if processes == 1 else f"in {processes} processes"


def displacement_field(first: dict, last: dict, bins: tuple[int, int] = ARROW_BINS) -> tuple:
    """Mean displacement (columns, rows) of the particles binned by where they started:
    ``(x, y, dx, dy)`` arrays of the bin centres and mean moves (NaN for an empty bin)."""
    c0 = np.asarray(first["particle_centre"]).astype(float)
    c1 = np.asarray(last["particle_centre"]).astype(float)
    x0 = measures.physical_x(first["particle_centre"])
    x1 = measures.physical_x(last["particle_centre"])
    width = first["species"].shape[1]
    height = max(float(c0[:, 0].max()) + 1.0, 1.0)
    bx = np.clip((x0 / width * bins[0]).astype(int), 0, bins[0] - 1)
    by = np.clip((c0[:, 0] / height * bins[1]).astype(int), 0, bins[1] - 1)
    xs, ys, dxs, dys = [], [], [], []
    for i in range(bins[0]):
        for j in range(bins[1]):
            inside = (bx == i) & (by == j)
            xs.append((i + 0.5) * width / bins[0])
            ys.append((j + 0.5) * height / bins[1])
            dxs.append(float(np.mean(x1[inside] - x0[inside])) if inside.any() else math.nan)
            dys.append(float(np.mean(c1[inside, 0] - c0[inside, 0])) if inside.any() else math.nan)
    return np.array(xs), np.array(ys), np.array(dxs), np.array(dys)


def displacement_arrows(runs: list[Any], ax: Any, title: str) -> None:
    """The mean of :func:`displacement_field` over ``runs`` (anything with the ``first`` and
    ``last`` snapshots of one run), as arrows on ``ax``, in physical units."""
    fields = [displacement_field(r.first, r.last) for r in runs]
    x, y = fields[0][0], fields[0][1]
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # bins no particle started in
        dx = np.nanmean([f[2] for f in fields], axis=0)
        dy = np.nanmean([f[3] for f in fields], axis=0) * math.sqrt(3) / 2
    ax.quiver(x, y * math.sqrt(3) / 2, dx, dy, angles="xy", scale_units="xy", scale=1)
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("x (cell widths)")


def _nanmean(values: list[float]) -> float:
    """The mean of the finite values, NaN when there are none."""
    finite = [v for v in values if np.isfinite(v)]
    return float(np.mean(finite)) if finite else math.nan


def _times(results: list[RunResult]) -> list[int | None]:
    return [r.t_all for r in results]


def _pick(results: dict[RunSpec, RunResult], **match: Any) -> list[RunResult]:
    return [r for s, r in sorted(results.items(), key=lambda kv: kv[0].seed)
            if all(getattr(s, k) == v for k, v in match.items())]  # fmt: skip


def _fig16_times(results: dict[RunSpec, RunResult], model: str, scenario: str,
                 h: int) -> list[int | None]:  # fmt: skip
    """T_all of the Fig 16 runs (with friction, stopped at T_all) at ``h``: not the heap runs
    of the same scenario and h."""
    return _times(_pick(results, model=model, scenario=scenario, h=h, friction=True,
                        stop_at_t_all=True))  # fmt: skip


def _plot(images: Path) -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    images.mkdir(parents=True, exist_ok=True)
    return plt


def fig16_specs(seeds: range, cycles: int) -> list[RunSpec]:
    names = ("fig14_medium", "fig15_large")
    return [RunSpec(m, name, h, True, s, cycles, True) for m in MODELS for name in names
            for h in AMPLITUDES for s in seeds]  # fmt: skip


def fig16_section(results: dict, seeds: range, cycles: int, images: Path) -> str:
    plt = _plot(images)
    lines = ["## T_all against the lift height (Fig 16)", "",
             "Median T_all over the seeds (censored runs count as later than every other; "
             f"`> {cycles}` when the median is among them), with wall friction.", "",
             "| h | CA medium | DEM medium | CA large | DEM large |",
             "| ---: | --- | --- | --- | --- |"]  # fmt: skip
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for k, (model, name) in enumerate([(m, n) for n in ("fig14_medium", "fig15_large")
                                       for m in MODELS]):  # fmt: skip
        mids, lows, highs = [], [], []
        for h in AMPLITUDES:
            times = _fig16_times(results, model, name, h)
            v = np.array([t if t is not None else cycles for t in times], float)
            mids.append(np.median(v))
            lows.append(np.percentile(v, 25))
            highs.append(np.percentile(v, 75))
        xs = np.array(AMPLITUDES) + (k - 1.5) * 0.08
        spread = [np.subtract(mids, lows), np.subtract(highs, mids)]
        label = f"{model.upper()} {name.split('_')[1]}"
        ax.errorbar(xs, mids, yerr=spread, marker="o", capsize=3, label=label)
    for h in AMPLITUDES:
        cells = [median_censored(_fig16_times(results, m, n, h), cycles)
                 for n in ("fig14_medium", "fig15_large") for m in MODELS]  # fmt: skip
        lines.append(f"| {h} | " + " | ".join(cells) + " |")
    ax.set_xlabel("lift h (rows; DEM: 0.825 h d)")
    ax.set_ylabel(f"T_all (cycles, cap {cycles})")
    ax.set_title(f"median and quartiles over {len(seeds)} seeds", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(images / "crosscheck_fig16.png", dpi=100)
    plt.close(fig)
    lines += [""]
    any_faster = False
    for name in ("fig14_medium", "fig15_large"):
        ca = [median_censored(_fig16_times(results, "ca", name, h), cycles)
              for h in AMPLITUDES]  # fmt: skip
        dem_2 = _fig16_times(results, "dem", name, 2)
        dem_4 = _fig16_times(results, "dem", name, 4)
        ca_2 = _fig16_times(results, "ca", name, 2)
        ca_4 = _fig16_times(results, "ca", name, 4)
        lines.append(f"- `{name}`: sooner at h = 4 than at h = 2 (`sooner`): CA "
                     f"{'yes' if sooner(ca_4, ca_2, cycles) else 'no'}, DEM "
                     f"{'yes' if sooner(dem_4, dem_2, cycles) else 'no'}; CA medians "
                     f"{', '.join(ca)} for h = 1..5.")  # fmt: skip
        faster = []
        for h in AMPLITUDES:
            ca_h = _fig16_times(results, "ca", name, h)
            if sooner(
                ca_h,
                _fig16_times(results, "dem", name, h),
                cycles,
            ):
                faster.append(h)
        lines.append(f"- `{name}`: the CA is sooner than the DEM (`sooner`) at h = "
                     f"{', '.join(map(str, faster)) or 'none'}.")  # fmt: skip
        any_faster = any_faster or bool(faster)
    if any_faster:
        lines += ["", "Where the CA is sooner, its intruders rise faster under the same lift than "
              "discs with real contacts do: the CA's ratchet (a void under an intruder filled "
              "at every tap) works at nearly every cycle, while the DEM's frictional bed "
              "dilates little per tap and its intruders climb by small steps. The CA's time "
                  "scale follows the paper's CA, not this reference (docs/model.md, Time "
                  "scale)."]  # fmt: skip
    return "\n".join(lines + ["", "![T_all against h](images/crosscheck_fig16.png)", ""])


def heap_specs(name: str, seeds: range, cycles: int) -> list[RunSpec]:
    h = int(load_scenario(name).container.profile.amplitude)
    return [RunSpec(m, name, h, f, s, cycles, False) for m in MODELS for f in (True, False)
            for s in seeds]  # fmt: skip


def heap_section(results: dict, name: str, seeds: range, cycles: int, images: Path) -> str:
    plt = _plot(images)
    h = int(load_scenario(name).container.profile.amplitude)
    lines = [f"## Heap, flanks and convection: `{name}` (h = {h})", "",
             f"After {cycles} cycles, means over {len(seeds)} seeds: the heap is the growth of "
             "`measures.centre_over_edges` since cycle 0 (rows; over the seeds where it is "
             "defined, not where intruders top a whole third), the flanks "
             "`measures.flank_angles` of the last bed (degrees; NaN where a flank has under two "
             "points in its band), the roll the mass-weighted mean displacement of what started "
             "in the middle third minus that of the 5 columns by each wall "
             "(`measures.band_displacement`, rows; positive: up the middle, down the walls), "
             "near walls the share of intruders at the surface near a wall (at most one "
             "intruder's width of bed between it and the wall: `measures.near_walls`).", "",
             "| model | wall friction | heap | roll | left flank | right flank | T_all "
             "| near walls |",
             "| --- | --- | ---: | ---: | ---: | ---: | --- | ---: |"]  # fmt: skip
    summary: dict = {}
    rolls: dict = {}
    for model in MODELS:
        for friction in (True, False):
            rs = _pick(results, model=model, scenario=name, friction=friction, stop_at_t_all=False)
            heap = _nanmean([r.heap for r in rs])  # NaN: intruders top a whole third
            left, right = (_nanmean([r.flanks[i] for r in rs]) for i in (0, 1))
            walls = float(np.mean([measures.near_walls(r.last) for r in rs]))
            roll = float(np.mean([band_roll(r.first, r.last) for r in rs]))
            summary[model, friction] = heap
            rolls[model, friction] = roll
            label = ("lift profile" if model == "ca" else "wall contacts") if friction else "none"
            lines.append(f"| {model.upper()} | {label} | {heap:+.1f} | {roll:+.1f} | {left:.0f} "
                         f"| {right:.0f} | {median_censored(_times(rs), cycles)} | "
                         f"{walls:.0%} |")  # fmt: skip
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.2), sharey=True)
    for ax, model in zip(axes, MODELS, strict=True):
        rs = _pick(results, model=model, scenario=name, friction=True, stop_at_t_all=False)
        displacement_arrows(rs, ax, f"{model.upper()}: mean displacement by starting place")
    axes[0].set_ylabel("height (cell widths)")
    fig.tight_layout()
    fig.savefig(images / f"crosscheck_{name}_convection.png", dpi=100)
    plt.close(fig)
    pictures = [save_frame(_pick(results, model=m, scenario=name, friction=True,
                                 stop_at_t_all=False)[0].last,
                           images / f"crosscheck_{name}_{m}.png") for m in MODELS]  # fmt: skip
    ca_heap = summary["ca", True] - summary["ca", False]
    dem_heap = summary["dem", True] - summary["dem", False]
    if not (np.isfinite(ca_heap) and np.isfinite(dem_heap)):
        heap_text = "not comparable: intruders top a whole third in every seed of one run"
    elif abs(ca_heap - dem_heap) <= 1.0:
        heap_text = "within a row of each other"
    elif ca_heap > dem_heap:
        heap_text = (
            "more in the CA: its lift profile holds the wall columns back harder than "
            "the DEM's wall contacts do"
        )
    else:
        heap_text = (
            "more in the DEM: the CA's lift profile, its only wall friction, misses "
            "part of what wall contacts do (wall shear, surface flow)"
        )
    roll_ca, roll_dem = rolls["ca", True], rolls["dem", True]
    roll_text = ("both roll the same way" if roll_ca * roll_dem > 0 and min(abs(roll_ca),
                 abs(roll_dem)) >= 0.5 else "they do not roll alike")  # fmt: skip
    lines += ["", f"Wall friction adds {ca_heap:+.1f} rows of heap in the CA and {dem_heap:+.1f} "
              f"in the DEM: {heap_text}. With wall friction the roll is {roll_ca:+.1f} rows in "
              f"the CA and {roll_dem:+.1f} in the DEM: {roll_text} (a roll under 0.5 row counts "
              "as none). The arrows show where each model's mass goes.", "",
              f"![convection](images/crosscheck_{name}_convection.png)", "",
              " ".join(f"![{m} last bed, seed {seeds[0]}](images/{p})"
                       for m, p in zip(MODELS, pictures, strict=True)), ""]  # fmt: skip
    return "\n".join(lines)


def band_roll(first: dict, last: dict) -> float:
    """Centre minus wall mass displacement between two snapshots of one run, rows
    (:func:`seg_env.lab.controls.centre_and_wall`)."""
    centre, wall = centre_and_wall(first, last)
    return centre - wall


def fig12_specs(seeds: range, cycles: int) -> list[RunSpec]:
    return [RunSpec(m, "fig12_no_friction", 4, False, s, cycles, False) for m in MODELS
            for s in seeds]  # fmt: skip


def fig12_section(results: dict, seeds: range, cycles: int, images: Path) -> str:
    lines = ["## Fig 12's split, without wall friction (uniform h = 4)", "",
             f"Intruder centre heights over the bed height after {cycles} cycles, all seeds "
             "together; two groups is `seg_env.lab.measures.two_groups`.", "",
             "| model | lowest fifth | 0.2-0.5 | upper half | two groups |",
             "| --- | ---: | ---: | ---: | --- |"]  # fmt: skip
    bottom, upper = {}, {}
    for model in MODELS:
        z = np.concatenate(
            [r.z_intruders for r in _pick(results, model=model, scenario="fig12_no_friction")]
        )
        bottom[model] = float(np.mean(z < 0.2))
        upper[model] = float(np.mean(z >= 0.5))
        lines.append(f"| {model.upper()} | {np.mean(z < 0.2):.0%} | "
                     f"{np.mean((z >= 0.2) & (z < 0.5)):.0%} | {np.mean(z >= 0.5):.0%} | "
                     f"{'yes' if two_groups(z) else 'no'} |")  # fmt: skip
    more = "the DEM" if bottom["dem"] > bottom["ca"] else "the CA"
    lines += ["", f"More intruders stay in the lowest fifth in {more} ({bottom['dem']:.0%} "
              f"against {bottom['ca']:.0%} in the CA); in the upper half: {upper['dem']:.0%} "
              f"in the DEM, {upper['ca']:.0%} in the CA.", ""]  # fmt: skip
    return "\n".join(lines + lowest_quarter_lines(results, cycles, images) + [""])


#: the cycles at which the lowest quarter's share is tabulated
LOWEST_CYCLES = (0, 10, 25, 50, 100, 150, 200)


def lowest_quarter_lines(results: dict, cycles: int, images: Path) -> list[str]:
    """Fig 12's bottom group against the cycle: the share of intruder centres in the bed's
    lowest quarter, mean over seeds ± standard error, in both models (reported; nothing is
    tuned to it, docs/model.md)."""
    plt = _plot(images)
    shown = [c for c in LOWEST_CYCLES if c <= cycles]
    lines = ["The paper's bottom group, against the cycle: the share of intruder centres in the "
             "bed's lowest quarter (the claims' item 6), mean over seeds ± standard error. "
             "Reported; no rule is set by it.", "",
             "| model | " + " | ".join(f"cycle {c}" for c in shown) + " |",
             "| --- |" + " ---: |" * len(shown)]  # fmt: skip
    fig, ax = plt.subplots(figsize=(6, 3.2))
    for model in MODELS:
        runs = _pick(results, model=model, scenario="fig12_no_friction")
        series = np.array([r.lowest_quarter[: cycles + 1] for r in runs], float)
        mean = series.mean(axis=0)
        se = series.std(axis=0, ddof=1) / math.sqrt(len(runs)) if len(runs) > 1 else 0 * mean
        cells = " | ".join(f"{mean[c]:.0%} ± {se[c]:.0%}" for c in shown)
        lines.append(f"| {model.upper()} | {cells} |")
        x = np.arange(len(mean))
        ax.plot(x, mean, label=model.upper())
        ax.fill_between(x, mean - se, mean + se, alpha=0.25)
    ax.set_xlabel("cycle")
    ax.set_ylabel("share in the lowest quarter")
    ax.set_ylim(0, None)
    ax.set_title(f"fig12_no_friction, uniform h = 4, {len(runs)} seeds", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(images / "crosscheck_fig12_lowest.png", dpi=100)
    plt.close(fig)
    return lines + ["", "![lowest quarter against the cycle](images/crosscheck_fig12_lowest.png)"]


#: The diffusion comparison: taps of a bed of small grains, counted from DIFFUSION_SETTLE on
#: (at most; a shorter run counts from its first quarter), tracers at least WALL_MARGIN cell
#: widths from a wall at the start.
DIFFUSION_TAPS = 40
DIFFUSION_SETTLE = 10
WALL_MARGIN = 5.0


def settle_tap(taps: int) -> int:
    """The tap from which the diffusion rate counts: ``DIFFUSION_SETTLE``, or the first
    quarter of a shorter run."""
    return min(DIFFUSION_SETTLE, taps // 4)


def small_bed() -> Scenario:
    """``fig14_medium``'s container and small grains, poured without its intruders."""
    sc = load_scenario("fig14_medium")
    small = tuple(g for g in sc.particles if g.species == "small")
    return dataclasses.replace(sc, name="fig14_small_grains", particles=small)


def diffusion_run(spec: tuple[str, int, int, int]) -> tuple[float, float]:
    """:func:`seg_env.measures.lateral_spread` of one (model, h, seed, taps) run of
    :func:`small_bed` under a uniform tap of h rows, x in cell widths from the left wall (the
    DEM's x in mm times `D_LATTICE`; the CA's `physical_x` less the half cell of the wall).
    ``model``: ``"dem"``, ``"ca"`` (the default fall) or ``"ca:<fall>"``."""
    model, h, seed, taps = spec
    bed = small_bed()
    if model.startswith("ca"):
        from seg_env.engine import Simulation

        if ":" in model:
            bed = bed.with_dynamics(fall=model.split(":", 1)[1])
        sim = Simulation(bed.with_profile(shape="uniform", amplitude=h), seed=seed)

        def read() -> np.ndarray:
            return measures.physical_x(sim.snapshot()["particle_centre"]) - 0.5

        def tap() -> None:
            sim.run_cycle()
    else:
        from seg_env.lab.dem import DemSimulation
        from seg_env.lab.dem.params import D_LATTICE

        dem = DemSimulation(bed, seed=seed, wall_friction=0.0)

        def read() -> np.ndarray:
            return dem.positions().x * D_LATTICE

        def tap() -> None:
            dem.run_cycle(h)

    x = [read()]
    for _ in range(taps):
        tap()
        x.append(read())
    x = np.array(x)
    width = bed.container.width
    inner = (x[0] > WALL_MARGIN) & (x[0] < width - WALL_MARGIN)
    return measures.lateral_spread(x, inner, settle_tap(taps))


def diffusion_section(seeds: range, cycles: int, on: Backend) -> str:
    """The sideways motion of the grains of a bed without intruders in both models."""
    taps = min(cycles, DIFFUSION_TAPS)
    models = ("dem", *(f"ca:{f}" for f in FALL_MODES))
    specs = [(m, h, s, taps) for m in models for h in AMPLITUDES for s in seeds]
    got = map_runs(diffusion_run, specs, on, desc="diffusion runs")

    def mean(model: str, h: int, which: int) -> float:
        return _nanmean([got[model, h, s, taps][which] for s in seeds])

    settle = settle_tap(taps)
    lines = ["## Sideways motion of a bed without intruders", "",
             f"`fig14_medium`'s 800 small grains poured without the intruders, tapped {taps} "
             "times by a uniform lift of h rows (the CA) or with frictionless walls (the DEM); "
             f"the grains that start at least {WALL_MARGIN:g} cell widths from a wall; means "
             "over the seeds. *Step²*: the mean squared sideways step of one tap; *rate*: the "
             f"mean squared sideways displacement from tap {settle} to tap {taps}, per tap "
             "(a diffusion rate, without the rattling in one tap's step). Cell widths squared. "
             "A measure other than a segregation time, for rules that would let a tapped bed "
             "rearrange (docs/model.md, the last sections). The CA under each value of "
             f"`dynamics.fall` (`{FALL_MODES[0]}` is the default).", ""]  # fmt: skip
    for which, title in ((0, "step²"), (1, "rate")):
        lines += [f"| h | DEM {title} | " + " | ".join(f"CA `{f}`" for f in FALL_MODES)
                  + " |", "| ---: | ---: |" + " ---: |" * len(FALL_MODES)]  # fmt: skip
        for h in AMPLITUDES:
            lines.append(f"| {h} | {mean('dem', h, which):.4f} | "
                         + " | ".join(f"{mean(f'ca:{f}', h, which):.4f}"
                                      for f in FALL_MODES) + " |")  # fmt: skip
        lines.append("")
    for f in FALL_MODES:
        ratios = [mean(f"ca:{f}", h, 0) / mean("dem", h, 0) for h in AMPLITUDES]
        if all(r == 0.0 for r in ratios):
            lines.append(
                f"- `{f}`: the grains do not move sideways at any h; the lifted bed "
                "of small grains lands exactly where it was lifted from."
            )
        else:
            lines.append(
                f"- `{f}`: step² {min(ratios):.2g} to {max(ratios):.2g} times the "
                "DEM's over h = " + f"{AMPLITUDES[0]}..{AMPLITUDES[-1]}."
            )
    return "\n".join(lines + [""])


def timing_section(cycles: int = 10) -> str:
    """Wall time per cycle of each model on `fig14_medium` (h = 3), in this process, one run."""
    from seg_env.engine import Simulation
    from seg_env.lab.dem import DemSimulation

    scenario = load_scenario("fig14_medium")
    ca = Simulation(scenario, seed=0)
    ca.run(5)
    t0 = time.perf_counter()
    ca.run(cycles)
    t_ca = (time.perf_counter() - t0) / cycles
    dem = DemSimulation(scenario, seed=0)
    dem.run_cycle(3)
    t0 = time.perf_counter()
    for _ in range(cycles):
        dem.run_cycle(3)
    t_dem = (time.perf_counter() - t0) / cycles
    return "\n".join(["## Wall time per cycle", "",
                      f"`fig14_medium`, h = 3, {cycles} cycles after warm-up, one process, "
                      "measured in this run:", "",
                      "| model | ms per cycle |", "| --- | ---: |",
                      f"| CA | {t_ca * 1e3:.2f} |", f"| DEM | {t_dem * 1e3:.1f} |", "",
                      f"The DEM takes {t_dem / t_ca:.0f} times the CA's time per cycle.",
                      ""])  # fmt: skip


def crosscheck(figures: list[str], seeds: int, cycles: int, out: Path,
               on: Backend = LOCAL) -> Path:  # fmt: skip
    """Run the chosen comparisons on ``on`` and write ``out/crosscheck.md`` with its pictures
    (a progress bar over the sections on a terminal)."""
    for f in figures:
        if f not in FIGURES:
            raise ValueError(f"figure: got {f!r}, expected one of {list(FIGURES)} or 'all'")
    chosen = first_test_seeds(seeds)
    images = out / "images"
    specs: list[RunSpec] = []
    if "fig16" in figures:
        specs += fig16_specs(chosen, cycles)
    for fig, name in (("fig14", "fig14_medium"), ("fig15", "fig15_large")):
        if fig in figures:
            specs += heap_specs(name, chosen, cycles)
    if "fig12" in figures:
        specs += fig12_specs(chosen, cycles)
    trend_seeds = first_test_seeds(max(seeds, TREND_SEEDS))
    if "trend" in figures:
        specs += trend_specs(trend_seeds)
    t0 = time.perf_counter()
    results = run_all(list(dict.fromkeys(specs)), on)
    which = "all" if list(figures) == list(FIGURES) else " ".join(figures)
    parts = [
        "# The CA against a DEM reference",
        "",
        f"Written by `seg-env crosscheck {which} --seeds {seeds} --max-cycles {cycles}`; "
        "every number below comes from that command. Test seeds "
        f"{chosen.start}..{chosen.stop - 1} (`seg_env.lab.seeds`), the same for both models; "
        "the DEM (`seg_env.lab.dem`, docs/dem.md) is pymunk's rigid discs at d = 1 mm, "
        "g = 9.81 m/s², tapped by a lift of 0.825 h d; its snapshots are rasterised onto "
        "the scenario's lattice so that both are measured by the same functions. "
        f"{len(results)} runs {where(on)}, {time.perf_counter() - t0:.0f} s.",
        "",
    ]
    bar = progress.bar(len(figures), "crosscheck", unit="section")

    def done(text: str) -> None:
        parts.append(text)
        bar.update()

    if "fig16" in figures:
        done(fig16_section(own(results, chosen, cycles), chosen, cycles, images))
    for fig, name in (("fig14", "fig14_medium"), ("fig15", "fig15_large")):
        if fig in figures:
            done(heap_section(own(results, chosen, cycles), name, chosen, cycles, images))
    if "fig12" in figures:
        done(fig12_section(own(results, chosen, cycles), chosen, cycles, images))
    if "diffusion" in figures:
        done(diffusion_section(chosen, cycles, on))
    if "rebound" in figures:
        from seg_env.lab.rebound import REBOUND_SEEDS, rebound_section

        done(rebound_section(first_test_seeds(max(seeds, REBOUND_SEEDS))))
    if "profile" in figures:
        from seg_env.lab.pertap import LAG_CANDIDATE, profile_section

        done(profile_section(images, after=LAG_CANDIDATE))
    if "rise" in figures:
        from seg_env.lab.pertap import rise_section

        done(rise_section())
    if "trend" in figures:
        done(trend_section(results, trend_seeds))
    bar.close()
    parts.append(timing_section())
    out.mkdir(parents=True, exist_ok=True)
    path = out / "crosscheck.md"
    path.write_text("\n".join(parts))
    return path


#: The DEM's trend with driving: fig15_large at two lifts, long runs (a report, not a target).
TREND_SCENARIO = "fig15_large"
TREND_LIFTS = (3, 5)
TREND_CYCLES = 1000
TREND_SEEDS = 8


def km_median(times: list[int | None], cap: int) -> float:
    """The Kaplan-Meier median of T_all (``scipy.stats.ecdf`` on censored data: None is
    censored at ``cap``); inf when the survival curve stays above one half."""
    from scipy.stats import CensoredData, ecdf

    done = [t for t in times if t is not None]
    if not done:
        return math.inf
    data = CensoredData(uncensored=done, right=[cap] * (len(times) - len(done)))
    sf = ecdf(data).sf
    below = np.flatnonzero(sf.probabilities <= 0.5)
    return float(sf.quantiles[below[0]]) if below.size else math.inf


def km_interval(times: list[int | None], cap: int, boot: int = 2000,
                seed: int = 0) -> tuple[float, float]:  # fmt: skip
    """A 95 % bootstrap interval of :func:`km_median` over the runs."""
    rng = np.random.default_rng(seed)
    picks = rng.integers(0, len(times), (boot, len(times)))
    values = np.array([km_median([times[i] for i in pick], cap) for pick in picks])
    lo, hi = np.percentile(values, [2.5, 97.5])
    return float(lo), float(hi)


def trend_specs(seeds: range) -> list[RunSpec]:
    return [RunSpec(m, TREND_SCENARIO, h, True, s, TREND_CYCLES, True) for m in MODELS
            for h in TREND_LIFTS for s in seeds]  # fmt: skip


def trend_section(results: dict, seeds: range) -> str:
    """Kaplan-Meier medians of T_all at each lift in both models, with bootstrap intervals;
    the slope of log T_all against log h where both medians exist."""
    cap = TREND_CYCLES
    lines = ["## The trend with driving, in dimensionless form", "",
             f"`{TREND_SCENARIO}` at h = {', '.join(map(str, TREND_LIFTS))}, up to {cap} "
             f"cycles, test seeds {seeds.start}..{seeds.stop - 1}: the Kaplan-Meier median "
             "T_all (scipy's `ecdf` on censored times) with a 95 % bootstrap interval over "
             f"seeds; where more than half the runs are censored, the bound (\"> {cap}\"). "
             "The slope of log T_all against log h is given where both medians exist. The "
             "times are each model's own (the DEM's tap is not the CA's cycle); only the "
             "slope compares. A report, not a target.", "",
             "| model | " + " | ".join(f"h = {h}: median [95 % CI], censored"
                                      for h in TREND_LIFTS) + " | slope |",
             "| --- |" + " --- |" * (len(TREND_LIFTS) + 1)]  # fmt: skip
    for m in MODELS:
        cells, medians = [], []
        for h in TREND_LIFTS:
            times = [results[RunSpec(m, TREND_SCENARIO, h, True, s, cap, True)].t_all
                     for s in seeds]  # fmt: skip
            med = km_median(times, cap)
            lo, hi = km_interval(times, cap)
            medians.append(med)
            censored = sum(t is None for t in times)
            shown = f"> {cap}" if not math.isfinite(med) else f"{med:g}"
            ci = ", ".join("> " + str(cap) if not math.isfinite(v) else f"{v:g}"
                           for v in (lo, hi))  # fmt: skip
            cells.append(f"{shown} [{ci}], {censored} of {len(times)}")
        if all(math.isfinite(v) for v in medians):
            slope = math.log(medians[1] / medians[0]) / math.log(TREND_LIFTS[1] / TREND_LIFTS[0])
            slope_text = f"{slope:+.2f}"
        else:
            slope_text = "—"
        lines.append(f"| {m.upper()} | " + " | ".join(cells) + f" | {slope_text} |")
    return "\n".join(lines + [""])
