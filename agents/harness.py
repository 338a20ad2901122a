"""The benchmark harness: every policy on the same fixed evaluation seeds, in parallel.

One native vector env holds one env per evaluation seed (reset with exactly those seeds), so
all seeds of a policy run in one batched call per cycle. Only each env's first episode counts.
"""

from __future__ import annotations

import csv
import dataclasses
import math
from collections.abc import Collection
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from seg_env.envs.disturbances import wrap
from seg_env.envs.task import info_of
from seg_env.envs.vector import VibratoryBedVectorEnv

EVAL_SEED_BASE = 10_000  # evaluation seeds are 10000, 10001, ...: never used for training
# two-sided 95 % Student t quantiles for 1..30 degrees of freedom (then the normal 1.96)
T95 = [12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179,
       2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064,
       2.060, 2.056, 2.052, 2.048, 2.045, 2.042]  # fmt: skip


def evaluation_seeds(n: int) -> list[int]:
    """The fixed evaluation seed set of size ``n``."""
    return [EVAL_SEED_BASE + i for i in range(n)]


def ci95(values: list[float]) -> tuple[float, float]:
    """Mean and half-width of its 95 % confidence interval (Student t)."""
    x = np.asarray(values, float)
    if x.size < 2:
        return float(x.mean()), float("nan")
    t = T95[x.size - 2] if x.size - 1 <= len(T95) else 1.96
    return float(x.mean()), float(t * x.std(ddof=1) / math.sqrt(x.size))


@dataclass
class Episode:
    """One evaluation episode of one policy."""

    policy: str
    seed: int
    episode_return: float
    cycles: int
    final_abs_s: float
    t_all: int | None  # first cycle with every intruder at the surface; None: censored
    energy: float  # sum over cycles of the mass-weighted mean lift, rows
    s_trace: list[float] = field(default_factory=list, repr=False)
    # only for the seeds run_policy was asked to record: observations (T + 1 rows, the reset's
    # first), actions, rewards, terminations, truncations (T rows), infos (T + 1 dicts, as
    # the single env gives them) and lifts (T rows of the lift per column, rows)
    trajectory: dict[str, Any] | None = field(default=None, repr=False)


#: fields of an Episode that stay out of episodes.csv
NOT_IN_CSV = ("s_trace", "trajectory")


def run_policy(policy: Any, name: str, env_kwargs: dict, seeds: list[int], max_cycles: int,
               record: Collection[int] = (),
               disturbances: tuple | list = ()) -> list[Episode]:  # fmt: skip
    """Run ``policy`` (a schedule or an SB3 model: anything with ``predict``) once per seed;
    the episodes of the seeds in ``record`` keep their whole trajectory (``Episode.trajectory``).
    ``disturbances``: the vector wrappers the policy acts through
    (:func:`seg_env.envs.disturbances.wrap`; a planner still reads the envs' exact states, and
    its actions go through the wrappers)."""
    venv = wrap(VibratoryBedVectorEnv(num_envs=len(seeds), max_episode_steps=max_cycles,
                                      **env_kwargs), disturbances)  # fmt: skip
    obs, info = venv.reset(seed=seeds)
    kept = [i for i, seed in enumerate(seeds) if seed in set(record)]
    trajectories = {i: {"observations": [obs[i].copy()], "actions": [], "rewards": [],
                        "terminations": [], "truncations": [], "infos": [single_info(info, i)],
                        "lifts": []} for i in kept}  # fmt: skip
    if hasattr(policy, "seed_episodes"):  # a policy with randomness of its own, per episode
        policy.seed_episodes(list(seeds))
    n = len(seeds)
    live = np.ones(n, bool)
    returns = np.zeros(n)
    energy = np.zeros(n)
    cycles = np.zeros(n, np.int64)
    t_all: list[int | None] = [None] * n
    traces: list[list[float]] = [[float(s)] for s in info["segregation_index"]]
    final_s = np.abs(np.asarray(info["segregation_index"], float))
    state = None
    starts = np.ones(n, bool)
    while live.any():
        if hasattr(policy, "plan"):  # a planner (agents.mpc) reads the envs' exact states
            actions = policy.plan(venv.unwrapped, live)
        else:
            actions, state = policy.predict(obs, state=state, episode_start=starts,
                                            deterministic=True)  # fmt: skip
        starts = np.zeros(n, bool)
        obs, rewards, terminated, truncated, info = venv.step(actions)
        lifts = venv.unwrapped.beds.lifts  # the lifts applied, after any actuator disturbance
        for i in kept:
            if live[i]:
                record_step(trajectories[i], obs[i], actions[i], rewards[i], terminated[i],
                            truncated[i], single_info(info, i), lifts[i])  # fmt: skip
        for i in np.flatnonzero(live):
            returns[i] += rewards[i]
            energy[i] += info["mean_lift"][i]
            cycles[i] += 1
            s = float(info["segregation_index"][i])
            traces[i].append(s)
            final_s[i] = abs(s)
            if t_all[i] is None and info["intruders_at_surface"][i] == info["n_intruders"][i]:
                t_all[i] = int(cycles[i])
        live &= ~(terminated | truncated)
    venv.close()
    if hasattr(policy, "close"):
        policy.close()
    return [Episode(name, seeds[i], float(returns[i]), int(cycles[i]), float(final_s[i]),
                    t_all[i], float(energy[i]), traces[i], finished(trajectories.get(i)))
            for i in range(n)]  # fmt: skip


def single_info(info: dict[str, Any], i: int) -> dict[str, Any]:
    """Env ``i``'s info as the single env gives it, from a vector env's batched info (the
    ``_key`` masks dropped)."""
    return info_of(unmasked(info), i)


def unmasked(info: dict[str, Any]) -> dict[str, Any]:
    """A batched info without its ``_key`` masks (nested dicts too)."""
    return {k: unmasked(v) if isinstance(v, dict) else v for k, v in info.items()
            if not k.startswith("_")}  # fmt: skip


def record_step(trajectory: dict[str, list], obs: np.ndarray, action: np.ndarray,
                reward: float, terminated: bool, truncated: bool, info: dict,
                lifts: np.ndarray) -> None:  # fmt: skip
    """Append one step to a trajectory being recorded."""
    trajectory["observations"].append(obs.copy())
    trajectory["actions"].append(np.array(action, copy=True))
    trajectory["rewards"].append(float(reward))
    trajectory["terminations"].append(bool(terminated))
    trajectory["truncations"].append(bool(truncated))
    trajectory["infos"].append(info)
    trajectory["lifts"].append(np.array(lifts, np.float32))


def finished(trajectory: dict[str, list] | None) -> dict[str, Any] | None:
    """A recorded trajectory's lists as arrays (infos stay a list of dicts)."""
    if trajectory is None:
        return None
    out: dict[str, Any] = {k: np.asarray(v) for k, v in trajectory.items() if k != "infos"}
    out["infos"] = trajectory["infos"]
    return out


def iqm(values: list[float]) -> float:
    """The interquartile mean: the mean of the middle half (25 % trimmed from each end)."""
    from scipy.stats import trim_mean

    return float(trim_mean(np.asarray(values, float), 0.25))


def read_episodes(path: Path) -> list[Episode]:
    """The episodes of an ``episodes.csv`` (without their S traces)."""
    out = []
    with open(path, newline="") as handle:
        for row in csv.DictReader(handle):
            out.append(Episode(row["policy"], int(row["seed"]), float(row["episode_return"]),
                               int(row["cycles"]), float(row["final_abs_s"]),
                               int(row["t_all"]) if row["t_all"] else None,
                               float(row["energy"])))  # fmt: skip
    return out


def summarise(episodes: list[Episode], max_cycles: int) -> dict[str, Any]:
    """Mean ± 95 % CI, median and interquartile mean of the return; mean ± CI of the final
    |S|; median T_all (censored runs counted); energy."""
    returns = [e.episode_return for e in episodes]
    ret, ret_ci = ci95(returns)
    s, s_ci = ci95([e.final_abs_s for e in episodes])
    en, en_ci = ci95([e.energy for e in episodes])
    reached = [e.t_all for e in episodes if e.t_all is not None]
    censored = len(episodes) - len(reached)
    if censored == 0:
        median = float(np.median(reached))
        t_all = f"{median:.0f}"
    elif censored * 2 >= len(episodes):
        t_all = f"> {max_cycles}"
    else:  # the median is among the reached ones: censored runs sort after every one of them
        median = float(np.median(reached + [math.inf] * censored))
        t_all = f"{median:.0f}" if math.isfinite(median) else f"> {max_cycles}"
    return {
        "policy": episodes[0].policy,
        "return": f"{ret:.2f} ± {ret_ci:.2f}",
        "median": f"{float(np.median(returns)):.2f}",
        "IQM": f"{iqm(returns):.2f}",
        "final |S|": f"{s:.3f} ± {s_ci:.3f}",
        "median T_all": t_all,
        "censored": f"{censored}/{len(episodes)}",
        "energy (rows)": f"{en:.0f} ± {en_ci:.0f}",
        "_return": ret,
    }


ORACLE = "mpc:clairvoyant"  # the upper reference of the optimality gap (a prefix of its name)


def add_gaps(rows: list[dict[str, Any]]) -> bool:
    """Each row's optimality gap, ``(return - random) / (oracle - random)`` of mean returns,
    against the clairvoyant mpc (1: as good as it; above 1 is possible and shown as it is);
    False, and nothing added, when the rows lack ``random`` or the oracle."""
    low = next((r["_return"] for r in rows if r["policy"] == "random"), None)
    top = next((r["_return"] for r in rows if r["policy"].startswith(ORACLE)), None)
    if low is None or top is None or top == low:
        return False
    for r in rows:
        r["gap"] = f"{(r['_return'] - low) / (top - low):.2f}"
    return True


def markdown_table(rows: list[dict[str, Any]]) -> str:
    keys = [k for k in rows[0] if not k.startswith("_")]
    lines = ["| " + " | ".join(keys) + " |", "| " + " | ".join("---" for _ in keys) + " |"]
    lines += ["| " + " | ".join(str(r[k]) for k in keys) + " |" for r in rows]
    return "\n".join(lines)


def write_results(episodes: list[Episode], rows: list[dict], out: Path, title: str) -> list[Path]:
    """CSV of every episode, the markdown table, and the two plots."""
    out.mkdir(parents=True, exist_ok=True)
    csv_path = out / "episodes.csv"
    with open(csv_path, "w", newline="") as handle:
        fields = [f.name for f in dataclasses.fields(Episode) if f.name not in NOT_IN_CSV]
        writer = csv.DictWriter(handle, fieldnames=fields)
        writer.writeheader()
        for e in episodes:
            writer.writerow({k: getattr(e, k) for k in fields})
    md_path = out / "summary.md"
    md_path.write_text(f"# {title}\n\n{markdown_table(rows)}\n")
    plots = plot_results(episodes, rows, out, title)
    return [csv_path, md_path, *plots]


def plot_results(episodes: list[Episode], rows: list[dict], out: Path, title: str) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    policies = [r["policy"] for r in rows]
    # one colour per policy (tab20 beyond 10), and a dashed line for every second one of them
    palette = plt.cm.tab10 if len(policies) <= 10 else plt.cm.tab20
    colours = [palette(k % palette.N) for k in range(len(policies))]
    fig, ax = plt.subplots(figsize=(7, 4))
    for k, name in enumerate(policies):
        traces = [e.s_trace for e in episodes if e.policy == name]
        length = max(len(t) for t in traces)
        padded = np.array([t + [t[-1]] * (length - len(t)) for t in traces])
        ax.plot(padded.mean(axis=0), label=name, color=colours[k], lw=1.3,
                ls="-" if k % 2 == 0 else "--")  # fmt: skip
    ax.axhline(0, color="0.6", lw=0.8)
    ax.set_xlabel("cycle")
    ax.set_ylabel("S (mean over seeds)")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    s_path = out / "s_vs_cycle.png"
    fig.savefig(s_path, dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 4))
    means, errs = [], []
    for name in policies:
        mean, half = ci95([e.episode_return for e in episodes if e.policy == name])
        means.append(mean)
        errs.append(0.0 if math.isnan(half) else half)
    ax.bar(range(len(policies)), means, yerr=errs, color=colours)
    ax.set_xticks(range(len(policies)), policies, rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("return (mean, 95 % CI)")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    r_path = out / "returns.png"
    fig.savefig(r_path, dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 4))
    data = [[e.episode_return for e in episodes if e.policy == name] for name in policies]
    ax.boxplot(data, positions=range(len(policies)), widths=0.6, showfliers=False)
    jitter = np.random.default_rng(0)  # only the dots' horizontal spread
    for k, values in enumerate(data):
        ax.scatter(k + jitter.uniform(-0.18, 0.18, len(values)), values, s=8, alpha=0.6,
                   color=colours[k])  # fmt: skip
    ax.set_xticks(range(len(policies)), policies, rotation=30, ha="right", fontsize=8)
    ax.set_ylabel("episode return (box: quartiles; dots: seeds)")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    d_path = out / "returns_distribution.png"
    fig.savefig(d_path, dpi=110)
    plt.close(fig)
    paths = [s_path, r_path, d_path, plot_return_energy(plt, episodes, policies, colours, out,
                                                        title)]  # fmt: skip
    recorded = {e.policy: e for e in episodes if e.trajectory is not None}
    if recorded:
        paths.append(plot_lift_profiles(plt, recorded, policies, out, title))
    return paths


def plot_return_energy(plt: Any, episodes: list[Episode], policies: list[str],
                       colours: list, out: Path, title: str) -> Path:  # fmt: skip
    """Mean return against mean energy per policy, each with its 95 % intervals."""
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for k, name in enumerate(policies):
        ret, ret_half = ci95([e.episode_return for e in episodes if e.policy == name])
        en, en_half = ci95([e.energy for e in episodes if e.policy == name])
        ax.errorbar(en, ret, xerr=0 if math.isnan(en_half) else en_half,
                    yerr=0 if math.isnan(ret_half) else ret_half, fmt="o", color=colours[k],
                    capsize=2, label=name)  # fmt: skip
    ax.set_xlabel("energy: the sum over cycles of the mass-weighted mean lift (rows)")
    ax.set_ylabel("return")
    ax.set_title(f"{title}\nmeans and 95 % intervals over seeds", fontsize=9)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    path = out / "return_vs_energy.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_lift_profiles(plt: Any, recorded: dict[str, Episode], policies: list[str], out: Path,
                       title: str) -> Path:  # fmt: skip
    """Each policy's lift per column against the cycle on its recorded seed, as heat maps
    on one colour scale."""
    names = [p for p in policies if p in recorded]
    cols = min(3, len(names))
    rows = math.ceil(len(names) / cols)
    top = max(float(recorded[n].trajectory["lifts"].max(initial=0)) for n in names) or 1.0
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.3 * rows + 0.6),
                             squeeze=False, sharex=True, sharey=True)  # fmt: skip
    for ax, name in zip(axes.flat, names, strict=False):
        lifts = recorded[name].trajectory["lifts"]
        image = ax.imshow(lifts.T, aspect="auto", origin="lower", cmap="viridis", vmin=0,
                          vmax=top, interpolation="nearest")  # fmt: skip
        ax.set_title(name, fontsize=8)
    for ax in axes.flat[len(names) :]:
        ax.axis("off")
    for ax in axes[-1]:
        ax.set_xlabel("cycle", fontsize=8)
    for ax in axes[:, 0]:
        ax.set_ylabel("column", fontsize=8)
    seed = recorded[names[0]].seed
    fig.suptitle(f"{title}\nlift per column (rows), evaluation seed {seed}", fontsize=9)
    fig.colorbar(image, ax=axes, shrink=0.8, label="lift (rows)")
    path = out / "lift_profiles.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
