"""``seg-env dataset``: a Minari dataset of one policy's episodes on the evaluation seeds.

The episodes are the benchmark harness's own (:func:`seg_env.agents.harness.run_policy` with
every seed recorded), so any policy the harness knows can be written: the schedules, the
shipped and trained PPO models, and both mpc modes (the mpc plans on the native vector env,
which is why the episodes are not collected through a single env). Replaying an episode's
actions in ``dataset.recover_environment()`` reset with the episode's seed gives its
observations, rewards and infos bit for bit.

The dataset id is ``seg_env/<task>/<policy>-v0`` (Minari's ``namespace/dataset_name-vN``, with
the namespace ``seg_env/<task>`` and the task from :func:`seg_env.envs.registry.task_of`), and
``<policy>`` is the harness's name of the policy as a slug (:func:`dataset_name`): lower case,
every run of other characters than ``a-z`` and ``0-9`` one ``-``, so ``random`` stays
``random``, ``inverse_tuned`` becomes ``inverse-tuned``, an mpc spec ``mpc:clairvoyant:32:10``
(harness name ``mpc:clairvoyant:K32:H10``) becomes ``mpc-clairvoyant-k32-h10``, a shipped
model ``ppo-mixing-s0`` stays ``ppo-mixing-s0`` and a run folder ``runs/ppo_X_s0`` becomes
``ppo-x-s0`` (a folder whose name does not start with ``ppo`` gets ``ppo-`` in front). The
id names neither the env's version, the seeds nor the cycle cap (the metadata does): a second
dataset of the same policy and task is refused unless ``--force`` replaces it.

What is stored, per episode (Minari's arrow format, lossless: no JPEG encoding):

- ``seed``: the evaluation seed the env was reset with;
- ``observations`` (T + 1 rows, the reset's first), ``actions``, ``rewards``,
  ``terminations`` and ``truncations`` (T rows), cast to the spaces' dtypes;
- ``infos``: the single env's info at every one of the T + 1 steps (the reset's first), a
  dict of arrays over the steps; the vector env's ``_key`` masks are dropped, and the nested
  ``rewards`` dict of reward terms is flattened to ``rewards/<term>`` keys
  (:data:`INFO_SEPARATOR`), because minari 0.5.4's arrow reader gives a nested dict back as an
  object array of dicts; :func:`nested_infos` turns the flat keys back into nested dicts.

The dataset's ``env_spec`` (and ``eval_env_spec``, the same) is the registered id's spec
with the keyword arguments the episodes used (the policy's ``obs``/``action`` from a model's
``config.yml``) and ``max_episode_steps`` set to ``--max-cycles``, so ``recover_environment``
gives the env the episodes ran in. ``ref_min_score`` is the ``random`` schedule's mean return
and ``ref_max_score`` the clairvoyant mpc's (``mpc:clairvoyant:K:H``, with the chosen policy's
K and H when it is an mpc, else ``--mpc-k``/``--mpc-h``), both on the same seeds and cycle cap,
computed by the benchmark's own task (:func:`seg_env.agents.cli.policy_task`):
``minari.get_normalized_score`` is then the benchmark's optimality gap
(:func:`seg_env.agents.harness.add_gaps`). When the chosen policy is one of the two, its own
episodes give the score. Every run is cut into the benchmark's chunks of seeds, and each
finished chunk is kept under ``runs/cache`` (:mod:`seg_env.cache`; ``--fresh`` runs it again),
so a repeated or interrupted command reuses what it finished. The cache keeps the recorded
trajectories too, about 2.5 times the dataset's size.

Everything is checked before any episode runs (policy, env, seeds, the output folder, an id
already there); the dataset is written into a hidden temporary folder under ``--out`` and
renamed into place, so a failure leaves nothing half-written.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import re
import shutil
import tempfile
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from seg_env import __version__
from seg_env.agents import harness
from seg_env.backend import LOCAL, chunks, run_tasks, set_threads
from seg_env.envs.registry import env_kwargs_of, task_of

#: The namespace of every dataset this writes (then the task: ``seg_env/mixing``).
NAMESPACE = "seg_env"
#: The version of a dataset id (``-v0``).
VERSION = 0
#: How nested info dicts are flattened: ``rewards`` -> ``rewards/segregation``, ...
INFO_SEPARATOR = "/"
#: Minari's storage format (pyarrow; minari's default, hdf5, needs h5py).
DATA_FORMAT = "arrow"
#: Where minari reads and writes datasets.
ROOT_VARIABLE = "MINARI_DATASETS_PATH"
AUTHOR = "seg_env"
#: The lower reference policy of the normalised score (the harness's optimality gap).
LOW = "random"
#: The prefix of the hidden temporary folders written under ``--out``.
TEMPORARY = ".seg-env-dataset-"


def dataset_name(policy_name: str) -> str:
    """The harness's name of a policy as a dataset-name slug (see the module)."""
    if policy_name.startswith("ppo:"):
        folder = policy_name.removeprefix("ppo:")
        policy_name = folder if folder.lower().startswith("ppo") else f"ppo-{folder}"
    slug = re.sub(r"[^a-z0-9]+", "-", policy_name.lower()).strip("-")
    if not slug:
        raise ValueError(f"policy: {policy_name!r} gives an empty dataset name")
    return slug


def dataset_id(env_id: str, policy_name: str) -> str:
    """``seg_env/<task>/<policy slug>-v0``."""
    return f"{NAMESPACE}/{task_of(env_id)}/{dataset_name(policy_name)}-v{VERSION}"


def default_root() -> Path:
    """Minari's own datasets root: ``$MINARI_DATASETS_PATH``, else ``~/.minari/datasets``."""
    return Path(os.environ.get(ROOT_VARIABLE) or Path.home() / ".minari" / "datasets")


#: ``(spec, env_id) -> (policy, name, env kwargs)``: :func:`seg_env.agents.cli.resolve_policy`
#: (handed in by the CLI, which imports this module: no import loop)
Resolve = Callable[[str, str], tuple[Any, str, dict]]


def recorded_task(resolve: Resolve, spec: str, env_id: str, seeds: list[int],
                  max_cycles: int) -> list[harness.Episode]:  # fmt: skip
    """One task: ``spec`` on one chunk of seeds, every episode's trajectory recorded (the
    recording twin of :func:`seg_env.agents.cli.policy_task`)."""
    policy, name, env_kwargs = resolve(spec, env_id)
    set_threads()  # again: loading a model imports torch
    return harness.run_policy(policy, name, {**env_kwargs_of(env_id), **env_kwargs}, seeds,
                              max_cycles, record=seeds)  # fmt: skip


def episodes_of(fn: Callable[..., list], first: tuple, spec: str, env_id: str,
                seeds: list[int], max_cycles: int, desc: str) -> list[harness.Episode]:  # fmt: skip
    """``fn(*first, spec, env_id, chunk, max_cycles)`` (a harness task) on every chunk of
    ``seeds``, in this process; each finished chunk kept in the enclosing
    :func:`seg_env.cache.resumable`'s cache."""
    tasks = [(*first, spec, env_id, chunk, max_cycles) for chunk in chunks(seeds)]
    return [e for part in run_tasks(fn, tasks, LOCAL, desc=desc) for e in part]


def without_masks(info: dict[str, Any]) -> dict[str, Any]:
    """An info without the vector env's ``_key`` masks (at every level): the single env's."""
    return {k: without_masks(v) if isinstance(v, dict) else v for k, v in info.items()
            if not (k.startswith("_") and k[1:] in info)}  # fmt: skip


def flat_info(info: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """A nested info as one level, ``outer/inner`` keys."""
    out: dict[str, Any] = {}
    for key, value in info.items():
        if isinstance(value, dict):
            out.update(flat_info(value, f"{prefix}{key}{INFO_SEPARATOR}"))
        else:
            out[prefix + key] = value
    return out


def flat_infos(infos: list[dict[str, Any]]) -> dict[str, list]:
    """An episode's T + 1 info dicts -> one list per (flattened) key, the masks dropped."""
    steps = [flat_info(without_masks(info)) for info in infos]
    keys = list(steps[0])
    for t, step in enumerate(steps):
        if set(step) != set(keys):
            raise RuntimeError(f"infos: step {t} has keys {sorted(step)}, the reset's "
                               f"{sorted(keys)}")  # fmt: skip
    # per-step scalars as lists (minari 0.5.4 cannot read back a 1-D array), arrays as arrays
    return {k: [step[k] for step in steps] for k in keys}


def nested_infos(infos: dict[str, Any]) -> dict[str, Any]:
    """A loaded episode's flat infos (``rewards/segregation``, ...) as nested dicts again."""
    out: dict[str, Any] = {}
    for key, value in infos.items():
        *outer, last = key.split(INFO_SEPARATOR)
        level = out
        for part in outer:
            level = level.setdefault(part, {})
        level[last] = value
    return out


def episode_buffer(episode: harness.Episode, observation_space: Any, action_space: Any) -> Any:
    """One recorded harness episode as a minari ``EpisodeBuffer``."""
    from minari.data_collector import EpisodeBuffer

    t = episode.trajectory
    if t is None:
        raise RuntimeError(f"episode of seed {episode.seed}: no trajectory recorded")
    return EpisodeBuffer(
        seed=int(episode.seed),
        observations=np.asarray(t["observations"], dtype=observation_space.dtype),
        actions=np.asarray(t["actions"], dtype=action_space.dtype),
        rewards=[float(r) for r in t["rewards"]],
        terminations=[bool(x) for x in t["terminations"]],
        truncations=[bool(x) for x in t["truncations"]],
        infos=flat_infos(t["infos"]),
    )


def env_spec(env_id: str, policy_env_kwargs: dict[str, Any], max_cycles: int) -> Any:
    """The registered id's ``EnvSpec`` with the kwargs the episodes ran with and their cap."""
    import gymnasium as gym

    import seg_env  # noqa: F401  (registers the ids)

    kwargs = {**env_kwargs_of(env_id), **policy_env_kwargs}
    return dataclasses.replace(gym.spec(env_id), kwargs=kwargs, max_episode_steps=max_cycles)


@contextlib.contextmanager
def datasets_root(folder: Path) -> Iterator[None]:
    """Minari's datasets root set to ``folder`` inside the block."""
    old = os.environ.get(ROOT_VARIABLE)
    os.environ[ROOT_VARIABLE] = str(folder)
    try:
        yield
    finally:
        if old is None:
            del os.environ[ROOT_VARIABLE]
        else:
            os.environ[ROOT_VARIABLE] = old


@dataclasses.dataclass
class Target:
    """Where a dataset goes: ``out / dataset_id``, written first into ``scratch``."""

    out: Path
    dataset_id: str
    scratch: Path
    made: Path | None  # the first folder of ``out`` this created (removed again on failure)

    @property
    def final(self) -> Path:
        return self.out / self.dataset_id

    def discard(self) -> None:
        """Remove the scratch folder, and the folders made for ``out`` if they are empty."""
        shutil.rmtree(self.scratch, ignore_errors=True)
        if self.made is None:
            return
        folder = self.out
        while True:
            try:
                folder.rmdir()
            except OSError:
                return
            if folder == self.made:
                return
            folder = folder.parent


def prepare(out: Path, dataset_id: str, force: bool) -> Target:
    """Check that ``dataset_id`` may be written into the datasets root ``out`` and make its
    scratch folder there; a ``ValueError`` (one line) when it is there already (without
    ``force``) or ``out`` cannot be written."""
    out = out.expanduser().absolute()
    if (out / dataset_id).exists() and not force:
        raise ValueError(f"--out: dataset {dataset_id} already exists in {out} (pass --force "
                         "to replace it)")  # fmt: skip
    made = next((p for p in [*reversed(out.parents), out] if not p.exists()), None)
    try:
        out.mkdir(parents=True, exist_ok=True)
        scratch = Path(tempfile.mkdtemp(prefix=TEMPORARY, dir=out))
    except OSError as err:
        Target(out, dataset_id, out / TEMPORARY, made).discard()
        raise ValueError(f"--out: cannot write a dataset into {out}: "
                         f"{err.strerror or err}") from None  # fmt: skip
    return Target(out, dataset_id, scratch, made)


def mean_return(episodes: list[harness.Episode], max_cycles: int) -> float:
    """The harness's mean return (the benchmark's ``_return``)."""
    return float(harness.summarise(episodes, max_cycles)["_return"])


def folder_bytes(folder: Path) -> int:
    """The total size of the files under ``folder``."""
    return sum(p.stat().st_size for p in folder.rglob("*") if p.is_file())


def write(target: Target, episodes: list[harness.Episode], spec: Any, policy_name: str,
          ref_min: float, ref_max: float, description: str,
          extra: dict[str, Any]) -> Path:  # fmt: skip
    """Write the dataset into the scratch folder, then rename it into place (replacing one
    already there); the namespace files minari writes are copied where they are missing."""
    import gymnasium as gym
    import minari

    probe = gym.make(spec)
    buffers = [episode_buffer(e, probe.observation_space, probe.action_space) for e in episodes]
    probe.close()
    with datasets_root(target.scratch), warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=r"`author_email` is set to None")
        warnings.filterwarnings("ignore", message=r"`code_permalink` is set to None")
        dataset = minari.create_dataset_from_buffers(
            target.dataset_id, buffers, env=spec, eval_env=spec, algorithm_name=policy_name,
            author=AUTHOR, ref_min_score=ref_min, ref_max_score=ref_max,
            num_episodes_average_score=len(episodes), description=description,
            data_format=DATA_FORMAT, requirements=[f"seg_env=={__version__}"],
            jpeg_encoding=False,
        )  # fmt: skip
        dataset.storage.update_metadata({"seg_env": extra})
    final = target.final
    final.parent.mkdir(parents=True, exist_ok=True)
    old = target.scratch / "replaced"
    if final.exists():  # --force: the old one aside, then the new one in its place
        final.rename(old)
    try:
        (target.scratch / target.dataset_id).rename(final)
    except OSError:
        if old.exists():
            old.rename(final)
        raise
    for path in sorted(target.scratch.rglob("namespace_metadata.json")):
        kept = target.out / path.relative_to(target.scratch)
        if not kept.exists():
            kept.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(path, kept)
    shutil.rmtree(target.scratch, ignore_errors=True)
    return final


def make_dataset(spec: str, env_id: str, seeds: list[int], max_cycles: int, out: Path,
                 resolve: Resolve, benchmark_task: Callable[..., list], mpc_k: int = 32,
                 mpc_h: int = 10, force: bool = False) -> dict[str, Any]:  # fmt: skip
    """Write the Minari dataset of ``spec`` (a harness policy spec, a bare ``mpc`` already
    expanded) on ``seeds`` into the datasets root ``out``; its summary. ``resolve`` and
    ``benchmark_task`` are :func:`seg_env.agents.cli.resolve_policy` and ``policy_task`` (the
    benchmark's task, which runs the references). The reference mpc takes ``mpc_k``/``mpc_h``
    unless ``spec`` is an mpc (then its own K and H)."""
    from seg_env.agents.mpc import MPC

    task_of(env_id)
    policy, name, policy_kwargs = resolve(spec, env_id)  # a bad policy, mpc K or H: here
    if isinstance(policy, MPC):
        mpc_k, mpc_h = policy.k, policy.horizon
    top = f"{harness.ORACLE}:{mpc_k}:{mpc_h}"
    top_name = resolve(top, env_id)[1]
    target = prepare(out, dataset_id(env_id, name), force)
    try:
        episodes = episodes_of(recorded_task, (resolve,), spec, env_id, seeds, max_cycles,
                               "dataset")  # fmt: skip
        refs = {}
        for ref, ref_name in ((LOW, LOW), (top, top_name)):
            if ref_name == name:  # the policy is the reference itself: its own episodes
                ran = episodes
            else:
                ran = episodes_of(benchmark_task, (), ref, env_id, seeds, max_cycles, ref_name)
            refs[ref_name] = mean_return(ran, max_cycles)
        ref_min, ref_max = refs[LOW], refs[top_name]
        env = env_spec(env_id, policy_kwargs, max_cycles)
        steps = sum(e.cycles for e in episodes)
        description = (
            f"{len(episodes)} episodes ({steps} steps) of the policy {name} on {env_id} "
            f"(kwargs {env.kwargs}), seeds {describe_seeds(seeds)}, at most {max_cycles} "
            f"cycles each, recorded by seg_env {__version__}'s benchmark harness "
            "(seg-env dataset). Each episode's seed resets recover_environment() to it. Infos: "
            "the env's info at each of the T + 1 steps (the reset's first), nested dicts "
            f"flattened to 'outer{INFO_SEPARATOR}inner' keys (rewards{INFO_SEPARATOR}<term>). "
            f"ref_min_score: {LOW}'s mean return, ref_max_score: {top_name}'s, on the same "
            "seeds: the normalised score is the benchmark's optimality gap."
        )
        extra = {"policy": name, "spec": spec, "env_id": env_id, "seeds": list(seeds),
                 "max_cycles": max_cycles, "reference_min": LOW, "reference_max": top_name,
                 "info_separator": INFO_SEPARATOR}  # fmt: skip
        final = write(target, episodes, env, name, ref_min, ref_max, description, extra)
    except BaseException:
        target.discard()
        raise
    return {"dataset_id": target.dataset_id, "path": final, "root": target.out,
            "episodes": len(episodes), "steps": steps, "bytes": folder_bytes(final),
            "ref_min_score": ref_min, "ref_max_score": ref_max, "reference_min": LOW,
            "reference_max": top_name}  # fmt: skip


def describe_seeds(seeds: list[int]) -> str:
    """``10000..10031`` for a run of consecutive seeds, else the list."""
    if len(seeds) > 1 and seeds == list(range(seeds[0], seeds[0] + len(seeds))):
        return f"{seeds[0]}..{seeds[-1]}"
    return ", ".join(str(s) for s in seeds)


def human_bytes(n: int) -> str:
    """``n`` bytes in kB / MB / GB (powers of 1000, as minari's ``dataset_size``)."""
    for unit, scale in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= scale:
            return f"{n / scale:.1f} {unit}"
    return f"{n} B"
