"""`seg-env reproduce`: the paper's Figs 11, 12, 14, 15 and 16 beside the model's results,
the surface flow (:mod:`seg_env.lab.repose`) and the uniform-lift control.

Every number in the written document comes from the runs made here, over fixed seed sets
(:mod:`seg_env.lab.seeds`): the figures and the control on the test seeds (by default; the first N
of them), the calibration tables on the calibration seeds 0..N-1. Runs that never reach
segregation are censored at the cycle cap and reported as such ("> cap" and a count), never
dropped.
"""

from __future__ import annotations

from functools import partial
from pathlib import Path

import numpy as np

from seg_env import metrics, progress
from seg_env.backend import map_seeds
from seg_env.engine import Simulation
from seg_env.lab import claims, measures, repose
from seg_env.lab.controls import (
    CONTROL_AMPLITUDES,
    CONTROL_CYCLES,
    CONTROL_SCENARIOS,
    CONTROL_SEEDS,
    control_markdown,
    control_summary,
    pooled,
)
from seg_env.lab.measures import two_groups
from seg_env.lab.plots import finish_plot, plot_survival, save_frame
from seg_env.lab.runs import (
    CALIBRATED,
    COLLISION_SENSITIVITY,
    calibrated,
    fig12_final_heights,
    fig12_heights,
    run_until,
    t_all_times,
)
from seg_env.lab.seeds import CALIBRATION_SEEDS, first_test_seeds
from seg_env.lab.stats import count_censored, describe_times, median_censored, median_value, sooner

SEED_SETS = ("test", "calibration")

FIGURES = ("fig11", "fig12", "fig14", "fig15", "fig16", "claims", "flow", "controls", "calibration")
#: The paper's uniform lift (Fig 12): an even amplitude, so a true translation on this lattice.
UNIFORM_AMPLITUDE = 4


#: The control run of the Calibration section: pile_small, h = 2, 100 cycles.
ROLL_PROBE = ("pile_small", 2, 100)
#: The mixed bed's control in the same table: fig14_medium, uniform h = 1, 100 cycles.
MIXED_PROBE = (1, 100)


def fig11(seeds: range, images: Path) -> str:
    lines = ["## Fig 11: piles of small, medium and large particles", "",
             "Paper: the small particles pack densely; piles of medium and large particles are "
             "partly packed, with voids between particles.", "",
             "| pile | packing fraction (mean over seeds) | per seed |",
             "| --- | ---: | --- |"]  # fmt: skip
    packing = {}
    pictures = []
    for name in ("pile_small", "pile_medium", "pile_large"):
        values = []
        for seed in seeds:
            snap = Simulation(calibrated(name), seed=seed).snapshot()
            values.append(metrics.packing_fraction(snap))
            if seed == seeds[0]:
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


def fig12(seeds: range, cycles: int, images: Path) -> str:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    checkpoints = tuple(sorted({0, cycles // 8, cycles // 4, cycles // 2, cycles}))
    results = map_seeds(partial(fig12_heights, checkpoints=checkpoints), seeds)
    runs = [heights for heights, _ in results]
    picture = save_frame(results[0][1], images / "fig12_final.png")
    lines = ["## Fig 12: no wall friction (uniform h = 4)", "",
             "Paper: the medium particles split into a group that rises to the surface and a "
             "group that stays at the bottom.", "",
             f"Ours, over {len(seeds)} seeds ({runs[0][0].size * len(seeds)} intruders); heights "
             "are "
             "intruder centres over the mean bed height; \"two groups\" is "
             "`seg_env.lab.measures.two_groups` (at least 5 % in the lowest fifth, at least half "
             "in the upper half, and the "
             "band 0.2-0.5 under half as dense as the bottom group):", "",
             "| cycle | lowest fifth | 0.2-0.5 | upper half | two groups |",
             "| ---: | ---: | ---: | ---: | --- |"]  # fmt: skip
    fig, ax = plt.subplots(figsize=(6, 3.2))
    for k in checkpoints:
        z = np.concatenate([run[k] for run in runs])
        split = two_groups(z)
        lines.append(f"| {k} | {np.mean(z < 0.2):.0%} | {np.mean((z >= 0.2) & (z < 0.5)):.0%} "
                     f"| {np.mean(z >= 0.5):.0%} | {'yes' if split else 'no'} |")  # fmt: skip
        if k in (0, cycles // 4, cycles):
            ax.hist(z, bins=20, range=(0, 1.3), histtype="step", linewidth=1.5,
                    label=f"cycle {k}")  # fmt: skip
    finish_plot(fig, ax, "intruder centre height / bed height", "intruders",
                f"fig12_no_friction, {len(seeds)} seeds",
                images / "fig12_histogram.png")  # fmt: skip
    final = two_groups(np.concatenate([run[cycles] for run in runs]))
    verdict = ("reproduced: after the last cycle a group still lies on the floor, apart from "
               "the risen one" if final else "not reproduced: no group stays at the bottom "
               "to the last cycle")  # fmt: skip
    lines += [
        "",
        f"After {cycles} cycles: {verdict}.",
        "",
        f"![histogram](images/fig12_histogram.png) ![final bed](images/{picture})",
        "",
    ]
    return "\n".join(lines)


def fig14_15(name: str, figure: str, seeds: range, cycles: int, images: Path) -> tuple[str, list]:
    scenario = calibrated(name)
    runs = map_seeds(partial(run_until, scenario, cycles=cycles, stop_at_t_all=False), seeds)
    h = int(scenario.container.profile.amplitude)
    flat = {
        a: map_seeds(partial(run_until, scenario.with_profile(shape="uniform", amplitude=a),
                             cycles=cycles, stop_at_t_all=False), seeds)
        for a in sorted({h, UNIFORM_AMPLITUDE})
    }  # fmt: skip
    picture = save_frame(runs[0].final, images / f"{figure}_final.png")
    t_all = [r.t_all for r in runs]
    heap = np.mean([r.heap for r in runs])
    heap_flat = ", ".join(
        f"{np.mean([r.heap for r in flat[a]]):.1f} with a uniform lift of {a}" for a in flat
    )
    if figure == "fig14":
        paper = (
            "all four intruders are at the surface by about 40 cycles; a heap of small "
            "particles forms in the centre; the risen intruders then move toward the walls"
        )
        near = 20 <= median_value(t_all) <= 80
        verdict = f": {'within' if near else 'not within'} a factor of two of the paper's 40"
    else:
        paper = (
            "the same as Fig 14 (a central heap, intruders moving to the walls), with a "
            "shorter segregation time than Fig 14's; no number is given"
        )
        verdict = ""  # compared with Fig 14's at the end, where both were run
    start = np.mean([measures.near_walls(Simulation(scenario, seed=s).snapshot()) for s in seeds])
    end = np.mean([measures.near_walls(r.final) for r in runs])
    text = "\n".join([
        f"## Fig {figure[3:]}: `{name}` with wall friction (h = {h} at the centre)", "",
        f"Paper: {paper}.", "",
        f"- T_first: {describe_times([r.t_first for r in runs], cycles)}",
        f"- T_all: {describe_times(t_all, cycles)}{verdict}",
        f"- heap (`run_until`: growth of the middle third's mean surface over the outer "
        f"thirds', in rows, over columns topped by a small particle, from the initial bed to "
        f"the last quarter of {cycles} cycles; mean over seeds): {heap:.1f} with wall "
        f"friction, {heap_flat} (a uniform lift of any h is a translation: see the "
        "control section).",
        "- at the walls (`measures.near_walls`: intruders at the surface with at most one "
        f"intruder's width of bed between them and a wall): {start:.0%} of the intruders at "
        f"the start, {end:.0%} after {cycles} cycles",
        "", f"![final bed, seed {seeds[0]}](images/{picture})", "",
    ])  # fmt: skip
    return text, t_all


def fig16(seeds: range, cycles: int, images: Path) -> str:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lines = ["## Fig 16: segregation time against lift amplitude", "",
             "Paper: the time to segregation falls as the amplitude and the size ratio grow.", "",
             "| h | medium T_all | large T_all |", "| ---: | --- | --- |"]  # fmt: skip
    fig, ax = plt.subplots(figsize=(6, 3.5))
    medians = {}
    raw = {}
    for k, name in enumerate(("fig14_medium", "fig15_large")):
        xs, mids, lows, highs = [], [], [], []
        for h in range(1, 6):
            sc = calibrated(name).with_profile(amplitude=h)
            times = t_all_times(sc, seeds, cycles)
            values = np.array([t if t is not None else cycles for t in times], float)
            xs.append(h + (k - 0.5) * 0.1)
            mids.append(np.median(values))
            lows.append(np.percentile(values, 25))
            highs.append(np.percentile(values, 75))
            medians[(name, h)] = describe_times(times, cycles)
            raw[(name, h)] = times
        ax.errorbar(xs, mids, yerr=[np.subtract(mids, lows), np.subtract(highs, mids)],
                    marker="o", capsize=3, label=name)  # fmt: skip
    for h in range(1, 6):
        lines.append(f"| {h} | {medians[('fig14_medium', h)]} | {medians[('fig15_large', h)]} |")
    finish_plot(fig, ax, "lift amplitude h (rows at the centre)", "T_all (median, IQR; capped)",
                f"{len(seeds)} seeds, cap {cycles} cycles", images / "fig16.png")  # fmt: skip
    lines.append("")
    for name in ("fig14_medium", "fig15_large"):
        faster = [sooner(raw[(name, h + 1)], raw[(name, h)], cycles) for h in range(1, 5)]
        steps = [f"{h}->{h + 1}: {'sooner' if f else 'not sooner'}"
                 for h, f in zip(range(1, 5), faster, strict=True)]  # fmt: skip
        lines.append(f"- `{name}`, T_all at the next amplitude (`seg_env.lab.reproduce.sooner`, "
                     f"censoring counted): {', '.join(steps)}.")  # fmt: skip
    survival_text = survival_figure(
        {f"{name}, h = {h}": raw[(name, h)] for name in ("fig14_medium", "fig15_large")
         for h in range(1, 6)}, cycles, f"Fig 16's lifts ({len(seeds)} seeds)",
        images / "survival_fig16.png", panels=("fig14_medium", "fig15_large"))  # fmt: skip
    ratio = [h for h in range(1, 6)
             if sooner(raw[("fig15_large", h)], raw[("fig14_medium", h)], cycles)]  # fmt: skip
    lower = [h for h in range(1, 6) if median_value(raw[("fig15_large", h)])
             < median_value(raw[("fig14_medium", h)])]  # fmt: skip
    lines += [f"- large sooner than medium (`sooner`, at every cycle) at h = "
              f"{', '.join(map(str, ratio)) or 'none'}; large median T_all below medium's at "
              f"h = {', '.join(map(str, lower)) or 'none'}.",
              "", "![fig16](images/fig16.png)", "", survival_text, ""]  # fmt: skip
    return "\n".join(lines)


def survival_figure(times: dict[str, list[int | None]], cycles: int, title: str, path: Path,
                    panels: tuple[str, ...] = ()) -> str:  # fmt: skip
    """Kaplan-Meier curves of T_all (the share of runs whose intruders are not all at the
    surface yet, censored runs counted up to ``cycles``), one per entry of ``times``; with
    ``panels``, one panel per prefix of the names. Returns the markdown that shows it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = [[k for k in times if k.startswith(p)] for p in panels] or [list(times)]
    fig, axes = plt.subplots(1, len(groups), figsize=(4.2 * len(groups), 3.4), sharey=True,
                             squeeze=False)  # fmt: skip
    for ax, names in zip(axes[0], groups, strict=True):
        for name in names:
            plot_survival(ax, times[name], cycles, name.split(", ")[-1] if panels else name)
        ax.set_xlabel("cycle")
        ax.set_title(names[0].split(",")[0] if panels else title, fontsize=9)
        ax.legend(fontsize=8)
        ax.set_xlim(0, cycles)
    axes[0][0].set_ylabel("share of runs not yet segregated")
    if panels:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return (
        f"Kaplan-Meier curves of T_all (scipy's `ecdf` on right-censored times; a tick at "
        f"{cycles} marks runs censored there):\n\n![survival of T_all](images/{path.name})"
    )


def roll_probe(seeds: range, **dynamics: float | str) -> tuple[float, float]:
    """Heap growth and centre - wall tracer displacement of the ROLL_PROBE control run."""
    name, h, cycles = ROLL_PROBE
    s = control_summary(calibrated(name, **dynamics), h, seeds, cycles)
    return float(s.mean.heap), float(s.roll())


def calibration(seeds: range, cycles: int) -> str:
    """Each value of ``dynamics.fall`` (Figs 12, 14 and 15 and the roll of a uniform lift),
    the restitution and the friction halved and doubled, and the lift profile's shape (Fig
    16's amplitudes for two shapes), on calibration seeds."""
    name, h, probe_cycles = ROLL_PROBE
    probe = f"`{name}`, uniform h = {h}, {probe_cycles} cycles"
    lines = ["## Calibration: the fall, the collisions, the lift profile", "",
             "The paper's synchronous update, the rigid fall, the rigid fall taken exactly "
             "lowest first (`lowest_first`), the synchronous update with the drop of two "
             "rows as its straight down (`synchronous_drop`) and the rigid fall started "
             "from the bottom up (`unzip`), the last three experiments "
             "(docs/model.md, the last sections): "
             f"median T_all of `fig14_medium` and `fig15_large` and Fig 12's split after "
             f"{cycles} cycles, the heap and roll (centre − wall tracer displacement) of "
             f"the control run {probe}, and the roll of `fig14_medium` under a uniform "
             f"h = {MIXED_PROBE[0]} for {MIXED_PROBE[1]} cycles (the control that "
             f"`tests/test_controls.py` holds to a row); calibration seeds "
             f"{seeds.start}..{seeds.stop - 1}.", "",
             "| fall | fig14 T_all | fig15 T_all | fig12: lowest fifth "
             "| fig12: two groups | control heap | control roll | fig14 roll, h = 1 |",
             "| --- | --- | --- | ---: | --- | ---: | ---: | ---: |"]  # fmt: skip
    variants = [
        ("synchronous (the paper's update)", {"fall": "synchronous"}),
        ("rigid (default)", {"fall": "rigid"}),
        ("lowest_first (experiment)", {"fall": "lowest_first"}),
        ("synchronous_drop (experiment)", {"fall": "synchronous_drop"}),
        ("unzip (experiment)", {"fall": "unzip"}),
    ]
    for label, dynamics in variants:
        cells = []
        for scenario_name in ("fig14_medium", "fig15_large"):
            sc = calibrated(scenario_name, **dynamics)
            times = t_all_times(sc, seeds, cycles)
            cells.append(f"{median_censored(times, cycles)} ({count_censored(times)} censored)")
        z = fig12_final_heights(seeds, cycles, **dynamics)
        heap, roll = roll_probe(seeds, **dynamics)
        split = "yes" if two_groups(z) else "no"
        mixed_h, mixed_cycles = MIXED_PROBE
        mixed = control_summary(calibrated("fig14_medium", **dynamics), mixed_h, seeds,
                                mixed_cycles).roll()  # fmt: skip
        lines.append(f"| {label} | {cells[0]} | {cells[1]} | {np.mean(z < 0.2):.0%} | "
                     f"{split} | {heap:+.2f} | {roll:+.2f} | {mixed:+.2f} |")  # fmt: skip
    lines += ["", "The collision parameters about their defaults (restitution 0.5 halved and "
              "raised to 0.75, since 1 never settles without friction; friction 0 against "
              "the first release's 0.2 and its half): "
              f"median T_all of `fig14_medium` and the control run {probe}.", "",
              "| parameter | value | fig14 T_all | control heap | control roll |",
              "| --- | ---: | --- | ---: | ---: |"]  # fmt: skip
    for field_name, values in COLLISION_SENSITIVITY:
        for value in values:
            sc = calibrated("fig14_medium", **{field_name: value})
            times = t_all_times(sc, seeds, cycles)
            heap, roll = roll_probe(seeds, **{field_name: value})
            t_all = f"{median_censored(times, cycles)} ({count_censored(times)} censored)"
            lines.append(f"| `{field_name}` | {value:g} | {t_all} | {heap:+.2f} | "
                         f"{roll:+.2f} |")  # fmt: skip
    lines += [
        "",
        "The lift profile and the update against the amplitude (Fig 16): median T_all at "
        "each centre lift h, with each scenario's `wall_layer` profile and the smooth "
        "`parabolic` one (same `edge_ratio`), in the rigid fall (the default), in the "
        "paper's synchronous update, in `lowest_first`, in `synchronous_drop` and in "
        "`unzip`.",
        "",
        "| scenario | profile | fall | h = 1 | h = 2 | h = 3 | h = 4 | h = 5 |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, shape, fall in LIFT_ROWS:
        cells = []
        for h in range(1, 6):
            sc = calibrated(name, fall=fall).with_profile(shape=shape, amplitude=h)
            times = t_all_times(sc, seeds, cycles)
            cells.append(f"{median_censored(times, cycles)} ({count_censored(times)} censored)")
        lines.append(f"| `{name}` | `{shape}` | {fall} | {' | '.join(cells)} |")
    lines += ["", same_bed_markdown(seeds)]
    return "\n".join(lines + [""])


#: The same-bed probe of the lift: uniform lifts tried from each bed, beds per seed, and the
#: uniform lift that carries the run from one bed to the next.
SAME_BED_LIFTS = (2, 4, 6)
SAME_BED_STATES = 12
SAME_BED_PATH_LIFT = 4


def same_bed_rises(
    seed: int,
    name: str = "fig14_medium",
    lifts: tuple[int, ...] = SAME_BED_LIFTS,
    states: int = SAME_BED_STATES,
) -> dict[int, tuple[list[int], list[int]]]:
    """One cycle at each uniform lift in ``lifts`` from the same beds: the states of one run
    of ``name`` at cycles 0..``states`` - 1 (a uniform lift of ``SAME_BED_PATH_LIFT`` between
    them). Per lift: the rise in rows of every intruder buried at the start of the cycle, and
    the rows the lift cut back in each cycle (``CycleStats.rows_lost``)."""
    sim = Simulation(calibrated(name), seed=seed)
    width = sim.width
    ids = metrics.intruder_ids(sim.snapshot())
    out: dict[int, tuple[list[int], list[int]]] = {h: ([], []) for h in lifts}
    for _ in range(states):
        start = sim.get_state()
        snap = sim.snapshot()
        buried = ~metrics.intruders_at_surface(snap)
        rows = snap["particle_centre"][ids, 0]
        for h in lifts:
            sim.set_state(start)
            lost = sim.run_cycle(np.full(width, h, np.int64)).rows_lost
            rise = sim.snapshot()["particle_centre"][ids, 0] - rows
            out[h][0].extend(int(v) for v in rise[buried])
            out[h][1].append(int(lost))
        sim.set_state(start)
        sim.run_cycle(np.full(width, SAME_BED_PATH_LIFT, np.int64))
    return out


def same_bed_markdown(seeds: range) -> str:
    """The Calibration section's table of :func:`same_bed_rises` over ``seeds``."""
    runs = map_seeds(same_bed_rises, seeds)
    lines = ["The rigid fall's ratchet against the lift, from the same beds: `fig14_medium`'s "
             f"states at cycles 0..{SAME_BED_STATES - 1} of a run at a uniform lift of "
             f"{SAME_BED_PATH_LIFT}, each the start of one cycle at each uniform lift L "
             f"(`same_bed_rises`; calibration seeds {seeds.start}..{seeds.stop - 1}): the "
             "mean rise of the intruders buried at the start of the cycle, the share of them "
             "that do not rise, and the rows the lift cut back per cycle (0: the lift is a "
             "translation; docs/model.md, The lift as a translation).", "",
             "| L | buried intruders | mean rise (rows) | no rise | rows cut back per cycle |",
             "| ---: | ---: | ---: | ---: | ---: |"]  # fmt: skip
    for h in SAME_BED_LIFTS:
        rises = np.array([v for r in runs for v in r[h][0]])
        lost = np.array([v for r in runs for v in r[h][1]])
        lines.append(f"| {h} | {rises.size} | {rises.mean():.2f} | {np.mean(rises == 0):.0%} | "
                     f"{lost.mean():.1f} |")  # fmt: skip
    return "\n".join(lines)


#: The rows of the Calibration section's amplitude table.
LIFT_ROWS = (
    ("fig14_medium", "wall_layer", "rigid"),
    ("fig14_medium", "parabolic", "rigid"),
    ("fig14_medium", "wall_layer", "synchronous"),
    ("fig14_medium", "wall_layer", "lowest_first"),
    ("fig14_medium", "wall_layer", "synchronous_drop"),
    ("fig14_medium", "wall_layer", "unzip"),
    ("fig15_large", "wall_layer", "rigid"),
    ("fig15_large", "wall_layer", "synchronous"),
    ("fig15_large", "wall_layer", "lowest_first"),
    ("fig15_large", "wall_layer", "synchronous_drop"),
    ("fig15_large", "wall_layer", "unzip"),
)


def controls(cycles: int) -> str:
    """The uniform-lift control on the test seeds (:mod:`seg_env.lab.controls`)."""
    rows = [
        control_summary(name, h, first_test_seeds(CONTROL_SEEDS[name]), cycles)
        for name in CONTROL_SCENARIOS
        for h in CONTROL_AMPLITUDES
    ]
    lines = [control_markdown(rows, cycles, CONTROL_SEEDS)]
    for name in CONTROL_SCENARIOS:
        group = [r for r in rows if r.scenario == name]
        for measure in ("left_minus_right", "intruder_split"):
            mean, err = pooled(group, measure)
            if np.isfinite(mean):
                lines.append(f"- `{name}`, {measure.replace('_', ' ')} pooled over h: "
                             f"{mean:+.3f} ± {err:.3f}")  # fmt: skip
    return "\n".join(lines + [""])


def reproduce(
    figures: list[str], seeds: int, cycles: int, out: Path, seed_set: str = "test"
) -> Path:
    """Run the figures' experiments and write ``out/reproduction.md`` with its pictures: the
    figures on the first ``seeds`` of ``seed_set`` ("test", the default, or "calibration"),
    the calibration tables on calibration seeds 0..``seeds`` - 1."""
    if seed_set not in SEED_SETS:
        raise ValueError(f"seed_set: got {seed_set!r}, expected one of {list(SEED_SETS)}")
    chosen = first_test_seeds(seeds) if seed_set == "test" else CALIBRATION_SEEDS[:seeds]
    images = out / "images"
    images.mkdir(parents=True, exist_ok=True)
    which = "all" if list(figures) == list(FIGURES) else " ".join(figures)
    parts = ["# Reproduction of the paper's figures", "",
             f"Written by `seg-env reproduce {which} --seeds {seeds} "
             f"--max-cycles {cycles}" + ("" if seed_set == "test" else f" --seed-set {seed_set}")
             + "`; every number below comes from that command. The runs "
             f"use the default dynamics `{CALIBRATED}` (docs/model.md), except the comparisons "
             f"of the Calibration section. Figures: {seed_set} seeds {chosen.start}.."
             f"{chosen.stop - 1} of each scenario (`seg_env.lab.seeds`: no parameter was chosen on "
             "the test seeds); calibration tables: calibration seeds "
             f"0..{seeds - 1}. Runs that never reach segregation are censored at {cycles} "
             f"cycles (\"> {cycles}\").", ""]  # fmt: skip
    bar = progress.bar(len(figures), "reproduce", unit="section")

    def done(text: str) -> None:
        parts.append(text)
        bar.update()

    if "fig11" in figures:
        done(fig11(chosen, images))
    if "fig12" in figures:
        done(fig12(chosen, cycles, images))
    both = {}
    for fig, name in (("fig14", "fig14_medium"), ("fig15", "fig15_large")):
        if fig in figures:
            text, both[name] = fig14_15(name, fig, chosen, cycles, images)
            done(text)
    if len(both) == 2:
        m, g = both["fig14_medium"], both["fig15_large"]
        lower = median_value(g) < median_value(m)
        parts += [f"Large against medium: median T_all {median_censored(g, cycles)} against "
                  f"{median_censored(m, cycles)}: {'lower' if lower else 'not lower'}; "
                  f"{'sooner' if sooner(g, m, cycles) else 'not sooner'} at every cycle "
                  "(`sooner`).", "", survival_figure(
                      {"fig14_medium": m, "fig15_large": g}, cycles,
                      f"Fig 14 against Fig 15 (h = 3, {len(chosen)} seeds)",
                      images / "survival_fig14_fig15.png"), ""]  # fmt: skip
    if "fig16" in figures:
        done(fig16(chosen, cycles, images))
    if "claims" in figures:
        done(claims.report(seeds, cycles, images))
    if "flow" in figures:
        done(repose.report(seeds, images))
    if "controls" in figures:
        done(controls(CONTROL_CYCLES))
    if "calibration" in figures:
        done(calibration(CALIBRATION_SEEDS[:seeds], cycles))
    bar.close()
    path = out / "reproduction.md"
    path.write_text("\n".join(parts))
    return path
