"""Per-tap mechanics, measured alike in the CA and the DEM: the measures that set the model's
excitation and lag rather than any segregation time (docs/model.md, Excitation and Intruder
lag).

- :func:`wall_profiles`: the mean vertical displacement of small grains per tap against the
  distance from the nearer wall (bins of ``WALL_BIN`` columns, both walls pooled), each
  profile divided by its own root-mean-square over the bins, so that shapes are compared and
  not sizes. It picks the default lift profile (:func:`profile_choice`).
- :func:`shell_rises`: the rise in one tap of each buried intruder relative to its shell of
  small grains (those whose centres lie within the intruder's radius plus ``SHELL`` small
  diameters), from the same start beds at each lift. Its growth with the lift, as ratios to
  h = 2, sets ``dynamics.intruder_lag`` (:func:`fit_lag`); the DEM climbs about ten times slower
  per tap, so only the ratios carry over.

Both read the CA's snapshots and the DEM's positions in lattice units (spacings of small
grains' centres: ``seg_env.lab.dem.raster.mm_to_lattice``), rises in rows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np

from seg_env import metrics
from seg_env.backend import map_seeds
from seg_env.codes import SMALL
from seg_env.engine import Simulation
from seg_env.lab.plots import finish_plot
from seg_env.lab.seeds import CALIBRATION_SEEDS
from seg_env.scenario import PROFILE_SHAPES, load_scenario

ROW = math.sqrt(3.0) / 2.0  # a row's height in small-grain spacings
#: The scenario, its centre lift and the taps of the wall profile (the issue's protocol).
PROFILE_SCENARIO = "fig14_medium"
PROFILE_H = 3
PROFILE_TAPS = 100
WALL_BIN = 5  # columns per bin of distance from the nearer wall
#: The shapes compared for the default lift profile (``uniform`` has no wall friction).
SHAPES = tuple(s for s in PROFILE_SHAPES if s != "uniform")
INCUMBENT = "wall_layer"
#: The calibration seeds of the wall profile (8 runs of ``PROFILE_TAPS`` taps).
PERTAP_SEEDS = CALIBRATION_SEEDS[:8]
#: The calibration seeds of the rise: 64 runs of ``RISE_STATES`` start beds, 512 per lift (at
#: 64 the DEM's rise at h = 2 is not told from 0, and its ratios are unbounded).
RISE_SEEDS = CALIBRATION_SEEDS[:64]
RISE_LIFTS = (2, 3, 4, 5)
RISE_STATES = 8  # start beds per seed
RISE_PATH_LIFT = 3  # the uniform tap between two start beds
SHELL = 2.0  # small diameters beyond the intruder's radius
#: The intruder lag set by :func:`fit_lag` on calibration seeds (docs/crosscheck.md, the rise):
#: the candidate that the claims' item 9 runs on the test seeds; the default keeps it off.
LAG_CANDIDATE = 0.5
#: The values of ``dynamics.intruder_lag`` the fit tries.
LAG_GRID = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8)
BOOTSTRAP = 2000


@dataclass(frozen=True)
class Bed:
    """Centres in lattice units (x across, y up), species and radii, in particle-id order."""

    x: np.ndarray
    y: np.ndarray
    species: np.ndarray
    radius: np.ndarray
    buried: np.ndarray  # per intruder (id order): not at the surface


def ca_bed(sim: Simulation) -> Bed:
    """The CA's bed in lattice units (intruder radius: half of ``metrics.intruder_diameter``)."""
    snap = sim.snapshot()
    centre = np.asarray(snap["particle_centre"], np.float64)
    species = np.asarray(snap["particle_species"])
    x = centre[:, 1] + 0.5 * (centre[:, 0].astype(np.int64) & 1)
    y = centre[:, 0] * ROW
    radius = np.where(species == SMALL, 0.5, 0.5 * metrics.intruder_diameter(snap))
    return Bed(x, y, species, radius, ~metrics.intruders_at_surface(snap))


def dem_bed(sim: Any) -> Bed:
    """The DEM's bed in lattice units; buried as the CA's measure reads its rasterised bed."""
    from seg_env.lab.dem import D_LATTICE, mm_to_lattice

    pos = sim.positions()
    x, y = mm_to_lattice(pos.x, pos.y)
    buried = ~metrics.intruders_at_surface(sim.snapshot())
    return Bed(x, y, pos.species, pos.radius * D_LATTICE, buried)


def relative_rises(before: Bed, after: Bed) -> list[float]:
    """Rows each buried intruder of ``before`` rose relative to its shell of small grains."""
    small = before.species == SMALL
    ids = np.flatnonzero(~small)
    out = []
    for k, i in enumerate(ids):
        if not before.buried[k]:
            continue
        near = small & (np.hypot(before.x - before.x[i], before.y - before.y[i])
                        <= before.radius[i] + SHELL)  # fmt: skip
        if not near.any():
            continue
        shell = float(np.mean(after.y[near] - before.y[near]))
        out.append(((after.y[i] - before.y[i]) - shell) / ROW)
    return out


def shell_rises(model: str, seed: int, lag: float = 0.0,
                fall: str = "rigid") -> dict[int, list[float]]:  # fmt: skip
    """Per start bed (``RISE_STATES`` of them, a uniform tap of ``RISE_PATH_LIFT`` between
    them), the mean relative rise of its buried intruders after one uniform tap at each of
    ``RISE_LIFTS`` from that same bed (nan: none buried). ``model``: "ca" (``dynamics.fall``
    ``fall``, ``intruder_lag`` = ``lag``) or "dem"."""
    scenario = load_scenario(PROFILE_SCENARIO).with_profile(shape="uniform")
    out: dict[int, list[float]] = {h: [] for h in RISE_LIFTS}
    if model == "ca":
        sim = Simulation(scenario.with_dynamics(intruder_lag=lag, fall=fall), seed=seed)
        width = sim.width
        for _ in range(RISE_STATES):
            start = sim.get_state()
            before = ca_bed(sim)
            for h in RISE_LIFTS:
                sim.set_state(start)
                sim.run_cycle(np.full(width, h, np.int64))
                rises = relative_rises(before, ca_bed(sim))
                out[h].append(float(np.mean(rises)) if rises else math.nan)
            sim.set_state(start)
            sim.run_cycle(np.full(width, RISE_PATH_LIFT, np.int64))
        return out
    from seg_env.lab.dem import DemSimulation

    sim = DemSimulation(scenario, seed=seed)
    for _ in range(RISE_STATES):
        start = sim.positions()
        before = dem_bed(sim)
        for h in RISE_LIFTS:
            sim.set_positions(start.x, start.y)
            sim.run_cycle(h)
            rises = relative_rises(before, dem_bed(sim))
            out[h].append(float(np.mean(rises)) if rises else math.nan)
        sim.set_positions(start.x, start.y)
        sim.run_cycle(RISE_PATH_LIFT)
    return out


@dataclass(frozen=True)
class RiseTable:
    """Per lift: the mean relative rise over start beds, and per h > 2 the ratio to h = 2 with
    its 95 % bootstrap interval over start beds (resampled jointly across the lifts)."""

    model: str
    lag: float
    fall: str
    beds: int
    mean: dict[int, float]
    ratio: dict[int, tuple[float, float, float]]
    per_bed: np.ndarray  # (lifts, beds): each start bed's mean relative rise at each lift


def rise_table(model: str, lag: float = 0.0, seeds: range = RISE_SEEDS, boot_seed: int = 0,
               fall: str = "rigid") -> RiseTable:  # fmt: skip
    """:func:`shell_rises` over ``seeds``, summarised."""
    runs = map_seeds(partial(shell_rises, model, lag=lag, fall=fall), seeds, size=1)
    per = {h: np.array([v for r in runs for v in r[h]]) for h in RISE_LIFTS}
    keep = np.all([np.isfinite(per[h]) for h in RISE_LIFTS], axis=0)
    per = {h: v[keep] for h, v in per.items()}
    n = int(keep.sum())
    rng = np.random.default_rng(boot_seed)
    picks = rng.integers(0, n, (BOOTSTRAP, n))
    base = per[RISE_LIFTS[0]]
    ratio = {}
    for h in RISE_LIFTS[1:]:
        point = float(per[h].mean() / base.mean())
        boot = per[h][picks].mean(axis=1) / base[picks].mean(axis=1)
        lo, hi = np.percentile(boot, [2.5, 97.5])
        ratio[h] = (point, float(lo), float(hi))
    return RiseTable(model, lag, fall, n, {h: float(v.mean()) for h, v in per.items()}, ratio,
                     np.array([per[h] for h in RISE_LIFTS]))  # fmt: skip


def grows(table: RiseTable) -> bool:
    """Whether the rise grows with the lift: some ratio's interval excludes 1."""
    return any(lo > 1.0 or hi < 1.0 for _, lo, hi in table.ratio.values())


def _log_ratios(per_bed: np.ndarray) -> np.ndarray:
    """log(mean rise at h / mean rise at h = 2), h = 3..5, of (lifts, beds) or of a stack of
    resamples (resamples, lifts, beds); nan where a ratio is not positive."""
    means = per_bed.mean(axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = means[..., 1:] / means[..., :1]
        return np.where(ratio > 0, np.log(np.where(ratio > 0, ratio, 1.0)), np.nan)


def lag_loss(ca: RiseTable, dem: RiseTable) -> float:
    """Least squares on log(ratio to h = 2), h = 3..5 (inf where a ratio is not positive)."""
    total = float(np.sum((_log_ratios(ca.per_bed) - _log_ratios(dem.per_bed)) ** 2))
    return total if math.isfinite(total) else math.inf


@dataclass(frozen=True)
class LagFit:
    """The least-squares lag (``best``) and, per lag, the 95 % bootstrap interval of its loss
    minus the best's (paired: the same resample of the DEM's beds for both, the CA's drawn
    independently); ``chosen``: the smallest lag not worse than the best by that interval (a
    flat minimum, where the CA's ratios saturate, does not pick a value: the smallest that
    fits as well does), or 0 when the DEM's rise does not grow."""

    losses: dict[float, float]
    best: float
    excess: dict[float, tuple[float, float]]
    chosen: float
    dem_grows: bool


def fit_lag(dem: RiseTable, tables: dict[float, RiseTable], boot_seed: int = 0) -> LagFit:
    """Fit ``dynamics.intruder_lag`` (:class:`LagFit`)."""
    losses = {lag: lag_loss(t, dem) for lag, t in tables.items()}
    best = min(losses, key=lambda lag: (losses[lag], lag))
    rng = np.random.default_rng(boot_seed)

    def resampled(t: RiseTable) -> np.ndarray:
        n = t.per_bed.shape[1]
        return t.per_bed[:, rng.integers(0, n, (BOOTSTRAP, n))].transpose(1, 0, 2)

    target = _log_ratios(resampled(dem))
    boot = {lag: np.sum((_log_ratios(resampled(t)) - target) ** 2, axis=1)
            for lag, t in tables.items()}  # fmt: skip
    excess = {}
    for lag in tables:
        lo, hi = np.nanpercentile(boot[lag] - boot[best], [2.5, 97.5])
        excess[lag] = (float(lo), float(hi))
    growing = grows(dem)
    chosen = min(lag for lag in tables if excess[lag][0] <= 0.0) if growing else 0.0
    return LagFit(losses, best, excess, chosen, growing)


def wall_profile(model: str, seed: int, shape: str = INCUMBENT, taps: int = PROFILE_TAPS,
                 lag: float = 0.0) -> np.ndarray:  # fmt: skip
    """Mean vertical displacement (rows) of small grains per tap against the distance from the
    nearer wall (bins of ``WALL_BIN`` inner columns, the nearest first), over taps 1..``taps``
    of ``PROFILE_SCENARIO`` at h = ``PROFILE_H``: the CA under ``shape`` (its bundled edge
    ratio), the DEM tapped uniformly with its wall contacts' friction on."""
    scenario = load_scenario(PROFILE_SCENARIO)
    width = scenario.container.width
    half = (width + 1) // 2
    n_bins = -(-half // WALL_BIN)
    total = np.zeros(n_bins)
    count = np.zeros(n_bins)
    if model == "ca":
        sim = Simulation(scenario.with_profile(shape=shape, amplitude=PROFILE_H)
                         .with_dynamics(intruder_lag=lag), seed=seed)  # fmt: skip
        bed, tap = ca_bed(sim), sim.run_cycle
        read = ca_bed
    else:
        from seg_env.lab.dem import DemSimulation

        sim = DemSimulation(scenario, seed=seed)
        bed, read = dem_bed(sim), dem_bed

        def tap() -> None:
            sim.run_cycle(PROFILE_H)

    small = bed.species == SMALL
    for _ in range(taps):
        tap()
        after = read(sim)
        column = np.clip(np.rint(bed.x - 1.25), 0, width - 1).astype(np.int64)
        distance = np.minimum(column, width - 1 - column)
        which = np.minimum(distance // WALL_BIN, n_bins - 1)
        dz = (after.y - bed.y) / ROW
        np.add.at(total, which[small], dz[small])
        np.add.at(count, which[small], 1)
        bed = after
    return total / np.maximum(count, 1)


def normalised(profile: np.ndarray) -> np.ndarray:
    """``profile`` divided by its own root-mean-square over the bins."""
    rms = float(np.sqrt(np.mean(np.square(profile))))
    return profile / rms if rms > 0 else profile


@dataclass(frozen=True)
class ProfileChoice:
    """The DEM's and each shape's mean normalised profile (per seed normalised, then averaged),
    and each shape's RMS difference from the DEM with a 95 % bootstrap interval over seeds."""

    dem: np.ndarray
    shapes: dict[str, np.ndarray]
    difference: dict[str, tuple[float, float, float]]
    chosen: str


def profile_choice(dem: list[np.ndarray], ca: dict[str, list[np.ndarray]],
                   boot_seed: int = 0) -> ProfileChoice:  # fmt: skip
    """The default shape: the smallest RMS difference from the DEM, unless its interval
    overlaps ``INCUMBENT``'s, which then stays."""
    d = np.array([normalised(p) for p in dem])
    rng = np.random.default_rng(boot_seed)
    dem_boot = d[rng.integers(0, len(d), (BOOTSTRAP, len(d)))].mean(axis=1)
    diff, means = {}, {}
    for shape, profiles in ca.items():  # the models' seeds are resampled independently
        c = np.array([normalised(p) for p in profiles])
        means[shape] = c.mean(axis=0)
        point = float(np.sqrt(np.mean((c.mean(axis=0) - d.mean(axis=0)) ** 2)))
        ca_boot = c[rng.integers(0, len(c), (BOOTSTRAP, len(c)))].mean(axis=1)
        boot = np.sqrt(np.mean((ca_boot - dem_boot) ** 2, axis=1))
        lo, hi = np.percentile(boot, [2.5, 97.5])
        diff[shape] = (point, float(lo), float(hi))
    best = min(diff, key=lambda s: diff[s][0])
    keep = INCUMBENT in diff and diff[best][2] >= diff[INCUMBENT][1]
    return ProfileChoice(d.mean(axis=0), means, diff, INCUMBENT if keep else best)


# ---------------------------------------------------------------- the crosscheck's sections


def _fmt_ci(v: tuple[float, float, float], digits: int = 2) -> str:
    return f"{v[0]:.{digits}f} [{v[1]:.{digits}f}, {v[2]:.{digits}f}]"


def profile_runs(seeds: range = PERTAP_SEEDS) -> tuple[list[np.ndarray], dict[str, list]]:
    """The DEM's and each shape's :func:`wall_profile` on ``seeds`` (the CA without lag)."""
    dem = map_seeds(partial(wall_profile, "dem"), seeds, size=1)
    ca = {s: map_seeds(partial(wall_profile, "ca", shape=s), seeds, size=1) for s in SHAPES}
    return dem, ca


def profile_section(images: Any, seeds: range = PERTAP_SEEDS, after: float | None = None) -> str:
    """The default lift profile chosen by the wall profile (a per-tap measure, not a time),
    with the table and its picture; ``after``: the same CA profiles re-measured with that
    intruder lag (the value set against the DEM), shown beside."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    dem, ca = profile_runs(seeds)
    choice = profile_choice(dem, ca)
    n_bins = len(choice.dem)
    labels = [f"{WALL_BIN * k}-{WALL_BIN * k + WALL_BIN - 1}" for k in range(n_bins)]
    lines = ["## The lift profile against the DEM's wall profile", "",
             f"The mean vertical displacement of small grains per tap against the distance from "
             f"the nearer wall (bins of {WALL_BIN} columns, both walls pooled), over taps "
             f"1..{PROFILE_TAPS} of `{PROFILE_SCENARIO}` at h = {PROFILE_H}, calibration seeds "
             f"{seeds.start}..{seeds.stop - 1}: the DEM tapped uniformly with its wall "
             "contacts' friction on, the CA's rigid fall under each bundled shape at its edge "
             "ratio (no intruder lag). Each seed's profile is divided by its own root-mean-"
             "square over the bins, so that the shape is compared and not the size; the RMS "
             "difference from the DEM's mean profile has a 95 % bootstrap interval over seeds. "
             f"The default is the nearest shape, unless its interval overlaps `{INCUMBENT}`'s, "
             f"which then stays (`seg_env.lab.pertap.profile_choice`).", "",
             "| distance from the wall (columns) | DEM | " + " | ".join(f"`{s}`" for s in SHAPES)
             + " |", "| --- | ---: |" + " ---: |" * len(SHAPES)]  # fmt: skip
    for k, label in enumerate(labels):
        lines.append(
            f"| {label} | {choice.dem[k]:+.2f} | "
            + " | ".join(f"{choice.shapes[s][k]:+.2f}" for s in SHAPES)
            + " |"
        )
    lines += ["", "| shape | RMS difference from the DEM [95 % CI] |", "| --- | ---: |"]
    for s in SHAPES:
        mark = " (chosen)" if s == choice.chosen else ""
        lines.append(f"| `{s}`{mark} | {_fmt_ci(choice.difference[s])} |")
    lines += ["", f"Chosen: `{choice.chosen}`.", ""]
    if after is not None:
        lag = after
        shipped = {s: map_seeds(partial(wall_profile, "ca", shape=s, lag=lag), seeds, size=1)
                   for s in SHAPES}  # fmt: skip
        lines += [f"After the lag was set, the same CA profiles with `intruder_lag` {lag:g} "
                  "(normalised; the default profile does not change again):", "",
                  "| shape | " + " | ".join(labels) + " | RMS difference |",
                  "| --- |" + " ---: |" * (n_bins + 1)]  # fmt: skip
        again = profile_choice(dem, shipped)
        for s in SHAPES:
            lines.append(f"| `{s}` | " + " | ".join(f"{v:+.2f}" for v in again.shapes[s])
                         + f" | {_fmt_ci(again.difference[s])} |")  # fmt: skip
        lines.append("")
    fig, ax = plt.subplots(figsize=(6, 3.4))
    x = np.arange(n_bins)
    ax.plot(x, choice.dem, "k-o", lw=2, label="DEM")
    for s in SHAPES:
        ax.plot(x, choice.shapes[s], "--", marker=".", label=s)
    ax.axhline(0, color="grey", lw=0.5)
    ax.set_xticks(x, labels)
    finish_plot(fig, ax, "distance from the nearer wall (columns)", "displacement / its RMS",
                f"small grains per tap, {PROFILE_SCENARIO}, h = {PROFILE_H}",
                images / "crosscheck_wall_profile.png")  # fmt: skip
    lines += ["![wall profile](images/crosscheck_wall_profile.png)", ""]
    return "\n".join(lines)


def rise_section(seeds: range = RISE_SEEDS) -> str:
    """The relative rise per tap in the DEM and in the CA at each lag of ``LAG_GRID``, the
    fitted lag, and the second candidate, ``unzip``, on the same beds."""
    dem = rise_table("dem", seeds=seeds)
    tables = {lag: rise_table("ca", lag, seeds=seeds) for lag in LAG_GRID}
    fit = fit_lag(dem, tables)
    lines = ["## An intruder's rise against its shell, per tap", "",
             f"From the same start beds ({RISE_STATES} per seed, calibration seeds "
             f"{seeds.start}..{seeds.stop - 1}, a uniform tap of {RISE_PATH_LIFT} between two; "
             f"`{PROFILE_SCENARIO}`), one uniform tap at each h: the rise of every buried "
             "intruder minus the mean rise of the small grains whose centres lie within its "
             f"radius plus {SHELL:g} small diameters (rows; each bed's mean over its buried "
             "intruders). The ratios to h = 2 have 95 % bootstrap intervals over start beds. "
             "`dynamics.intruder_lag` is set by least squares on log(ratio to h = 2), h = 3..5, "
             "over the grid below (`seg_env.lab.pertap.fit_lag`); the DEM climbs about ten "
             "times slower per tap, so only the ratios carry over.", "",
             "| model | beds | " + " | ".join(f"h = {h}" for h in RISE_LIFTS) + " | "
             + " | ".join(f"{h} / 2 [95 % CI]" for h in RISE_LIFTS[1:]) + " | loss |",
             "| --- | ---: |" + " ---: |" * (2 * len(RISE_LIFTS))]  # fmt: skip

    def row(label: str, t: RiseTable, loss: str) -> str:
        return (f"| {label} | {t.beds} | " + " | ".join(f"{t.mean[h]:+.3f}" for h in RISE_LIFTS)
                + " | " + " | ".join(_fmt_ci(t.ratio[h]) for h in RISE_LIFTS[1:])
                + f" | {loss} |")  # fmt: skip

    header = len(lines) - 2  # the table's header and its rule, repeated for the second table
    lines.append(row("DEM", dem, "—"))
    for lag, t in tables.items():
        lines.append(row(f"CA, lag {lag:g}", t, f"{lag_loss(t, dem):.2f}"))
    growth = grows(dem)
    lines += ["", f"The DEM's rise {'grows' if growth else 'does not grow'} with h "
              f"({'some' if growth else 'no'} ratio's interval excludes 1). Least squares: "
              f"lag {fit.best:g}. Each lag's loss "
              "minus the best's, 95 % bootstrap interval over start beds (the DEM's resampled "
              "alike for both): " + ", ".join(f"{lag:g}: [{lo:+.2f}, {hi:+.2f}]"
                                              for lag, (lo, hi) in fit.excess.items())
              + f". The smallest lag not worse than the best: **{fit.chosen:g}**, the value "
              "set: an option, which the default keeps off (docs/reproduction.md, Claims item "
              "9, gives every claim under it on the test seeds). No lag reaches the DEM's "
              "ratios: the CA's rise at h = 2 includes the rigid fall's own lag at the start "
              "of a fall, which the lift does not change (docs/model.md), and it bounds the "
              "ratios the lag can reach.", ""]  # fmt: skip
    unzip = rise_table("ca", 0.0, seeds=seeds, fall="unzip")
    closest = "the intruder lag" if fit.losses[fit.chosen] <= lag_loss(unzip, dem) else "unzip"
    lines += ["The second candidate, `dynamics.fall: unzip` (the rigid fall started from the "
              "bottom up, a dilation in flight that deepens with the lift; no parameter), on "
              "the same beds:", "", lines[header], lines[header + 1],
              row("CA, `unzip`", unzip, f"{lag_loss(unzip, dem):.2f}"),
              "", f"Nearer the DEM's ratios on these calibration beds: {closest} (loss "
              f"{fit.losses[fit.chosen]:.2f} at lag {fit.chosen:g} against "
              f"{lag_loss(unzip, dem):.2f}). Both stay options; docs/reproduction.md's Claims "
              "items 8 and 9 give every claim under each on the test seeds.", ""]  # fmt: skip
    return "\n".join(lines)
