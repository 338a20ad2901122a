"""`seg-env simulate`: run a scenario, record its measures per cycle, write CSV and pictures."""

from __future__ import annotations

import csv
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from seg_env import metrics, render
from seg_env.codes import SPECIES_VOID
from seg_env.engine import Simulation
from seg_env.scenario import Scenario

CSV_FIELDS = [
    "cycle",
    "substeps",
    "moves",
    "at_rest",
    "lifted",
    "rows_lost",
    "segregation_index",
    "lacey_index",
    "rose_index",
    "packing_fraction",
    "bed_height",
    "intruders_at_surface",
]


@dataclass
class RunRecord:
    """What a run recorded: one row of measures per cycle (cycle 0 is the initial bed)."""

    scenario: str
    seed: int
    cycles: int
    rows: list[dict] = field(default_factory=list)
    at_surface: list[np.ndarray] = field(default_factory=list)
    snapshots: dict[int, dict] = field(default_factory=dict)  # cycle -> snapshot
    seconds: float = 0.0

    @property
    def t_first(self) -> int | None:
        return metrics.first_and_all(self.at_surface)[0]

    @property
    def t_all(self) -> int | None:
        return metrics.first_and_all(self.at_surface)[1]


def measure_row(snap: dict, stats: object | None, bin_size: int) -> tuple[dict, np.ndarray]:
    """One CSV row for a snapshot (and the cycle's stats), and which intruders are on top."""
    at_top = metrics.intruders_at_surface(snap)
    row = {
        "cycle": snap["cycle"],
        "substeps": getattr(stats, "substeps", 0),
        "moves": getattr(stats, "moves", 0),
        "at_rest": int(getattr(stats, "at_rest", True)),
        "lifted": getattr(stats, "lifted", 0),
        "rows_lost": getattr(stats, "rows_lost", 0),
        "segregation_index": metrics.segregation_index(snap),
        "lacey_index": metrics.lacey_index(snap, bin_size),
        "rose_index": metrics.rose_index(snap, bin_size),
        "packing_fraction": metrics.packing_fraction(snap),
        "bed_height": metrics.bed_height(snap),
        "intruders_at_surface": int(at_top.sum()),
    }
    heights = metrics.centre_heights(snap)
    for p in metrics.intruder_ids(snap):
        row[f"height_{p}"] = heights[p]
    return row, at_top


def run(
    scenario: Scenario,
    cycles: int,
    seed: int = 0,
    keep_every: int = 1,
    progress: bool = True,
) -> RunRecord:
    """Run ``cycles`` cycles of the scenario's own lift profile, measuring after each."""
    from tqdm import tqdm

    start = time.perf_counter()
    sim = Simulation(scenario, seed=seed)
    record = RunRecord(scenario.name, seed, cycles)
    snap = sim.snapshot()
    bin_size = 2 * metrics.intruder_diameter(snap)
    row, top = measure_row(snap, None, bin_size)
    record.rows.append(row)
    record.at_surface.append(top)
    record.snapshots[0] = snap
    bar = tqdm(range(1, cycles + 1), desc=scenario.name, unit="cycle", disable=not progress)
    for k in bar:
        stats = sim.run_cycle()
        snap = sim.snapshot()
        row, top = measure_row(snap, stats, bin_size)
        record.rows.append(row)
        record.at_surface.append(top)
        if k % keep_every == 0 or k == cycles or k == cycles // 2:
            record.snapshots[k] = snap
    record.seconds = time.perf_counter() - start
    return record


def write_csv(record: RunRecord, path: Path) -> None:
    fields = CSV_FIELDS + [k for k in record.rows[0] if k.startswith("height_")]
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields)
        writer.writeheader()
        writer.writerows(record.rows)


def crop_rows(record: RunRecord) -> int:
    """Grid rows that hold everything the run showed, plus a margin of 4."""
    top = 0
    for snap in record.snapshots.values():
        occupied = np.nonzero(np.asarray(snap["species"])[1:-1, 1:-1] > SPECIES_VOID)[0]
        if occupied.size:
            top = max(top, int(occupied.max()) + 1)
    first = next(iter(record.snapshots.values()))
    return min(first["species"].shape[0], top + 1 + 4)


def plot_heights(record: RunRecord, path: Path) -> None:
    """Intruder heights and the bed height (top), S (bottom) against cycle, as PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cycles = [r["cycle"] for r in record.rows]
    keys = [k for k in record.rows[0] if k.startswith("height_")]
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    for i, key in enumerate(keys):
        colour = render.INTRUDER_RGB[i % len(render.INTRUDER_RGB)] / 255.0
        top.plot(cycles, [r[key] for r in record.rows], color=colour, lw=1.4,
                 label=f"intruder {key.split('_')[1]}")  # fmt: skip
    top.plot(cycles, [r["bed_height"] for r in record.rows], "k--", lw=1, label="bed height")
    top.set_ylabel("height of centre (rows)")
    top.legend(fontsize=7, ncol=3, loc="lower right")
    bottom.plot(cycles, [r["segregation_index"] for r in record.rows], color="k", lw=1.2)
    bottom.axhline(0.0, color="0.6", lw=0.8)
    bottom.set_ylabel("S")
    bottom.set_xlabel("cycle")
    for ax in (top, bottom):
        for t, style in ((record.t_first, ":"), (record.t_all, "-.")):
            if t is not None:
                ax.axvline(t, color="0.4", ls=style, lw=0.9)
    top.set_title(
        f"{record.scenario}, seed {record.seed}: T_first = {describe(record.t_first, record)}, "
        f"T_all = {describe(record.t_all, record)}",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def describe(t: int | None, record: RunRecord) -> str:
    return f"not reached in {record.cycles} cycles" if t is None else f"{t} cycles"


def write_outputs(record: RunRecord, out: Path, scale: int = 6) -> list[Path]:
    """CSV, PNG snapshots (initial, middle, final), a GIF of the run and the height plot."""
    out.mkdir(parents=True, exist_ok=True)
    written = []
    path = out / "metrics.csv"
    write_csv(record, path)
    written.append(path)
    rows = crop_rows(record)
    middle = record.cycles // 2
    pictures = {0: "initial"}
    if 0 < middle < record.cycles:
        pictures[middle] = f"cycle{middle:04d}"
    pictures[record.cycles] = "final" if record.cycles > 0 else "initial"
    for k, name in pictures.items():
        path = out / f"snapshot_{name}.png"
        render.write_png(path, render.frame(record.snapshots[k], scale=scale, rows=rows))
        written.append(path)
    frames = [render.frame(record.snapshots[k], scale=scale, rows=rows)
              for k in sorted(record.snapshots)]  # fmt: skip
    path = out / "run.gif"
    render.write_gif(path, frames, fps=10)
    written.append(path)
    path = out / "heights.png"
    plot_heights(record, path)
    written.append(path)
    return written
