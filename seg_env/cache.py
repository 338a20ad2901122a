"""Finished tasks kept on disk, so that a long run interrupted goes on where it stopped.

``seg-env reproduce``, ``crosscheck`` and ``benchmark`` (and ``make baselines``) run inside
:func:`resumable`: every task that :func:`seg_env.backend.run_tasks` runs is then stored by
``joblib.Memory`` under ``runs/cache/``, and a restarted run takes the stored result instead of
computing it again. The key of a task is the hash of its function and arguments together with
:func:`source_hash`: every source file of the package (the numba kernels included), its bundled
YAML and shipped models, and the user's scenario and tuned-schedule files. A version string
alone would go stale; an edit anywhere in the package makes every result new.

``--fresh`` computes every task again (and stores the new results). ``make clean`` removes
``runs/``, the cache with it.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

#: Where the cache lives by default (relative to the working folder).
CACHE_DIR = Path("runs") / "cache"
#: Test-only hook: when set to k, a run stops (:class:`StoppedForTestError`) before computing
#: a task once k tasks have been computed in this process. Never set outside tests.
STOP_AFTER = "SEG_ENV_TEST_STOP_AFTER"
#: The suffixes of the files that make :func:`source_hash`.
HASHED_SUFFIXES = (".py", ".yaml", ".yml", ".zip")


class StoppedForTestError(RuntimeError):
    """Raised by the test-only :data:`STOP_AFTER` hook."""


@dataclass(frozen=True)
class CacheSpec:
    """Where results are kept, and whether to compute them again (``fresh``)."""

    folder: str
    fresh: bool = False


#: Tasks computed (not taken from the cache) in this process; the resume test counts them.
COMPUTED = [0]
_CURRENT: list[CacheSpec | None] = [None]


def _package_roots() -> list[Path]:
    roots = []
    for package in ("seg_env", "seg_env.agents", "seg_env.configs"):
        root = Path(str(resources.files(package)))
        if all(not root.is_relative_to(r) for r in roots):
            roots.append(root)
    return roots


@functools.cache
def _bundled_hash() -> str:
    digest = hashlib.sha256()
    for root in _package_roots():
        for path in sorted(root.rglob("*")):
            if path.suffix in HASHED_SUFFIXES and "__pycache__" not in path.parts:
                digest.update(str(path.relative_to(root)).encode() + b"\0")
                digest.update(path.read_bytes())
    return digest.hexdigest()


def source_hash() -> str:
    """The sha256 of the package's sources, bundled data and the user's files that change
    results (``SEG_ENV_SCENARIOS``' scenarios, the user folder's tuned schedules)."""
    from seg_env.resources import user_dir, user_scenario_dirs

    digest = hashlib.sha256(_bundled_hash().encode())
    user_files = [user_dir() / "tuned_schedules.yaml"]
    for folder in user_scenario_dirs():
        user_files += sorted(folder.glob("*.yaml")) if folder.is_dir() else []
    for path in user_files:
        if path.is_file():
            digest.update(str(path).encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


@contextlib.contextmanager
def resumable(fresh: bool = False, folder: str | os.PathLike = CACHE_DIR) -> Iterator[CacheSpec]:
    """Keep the results of the tasks run inside the block in ``folder`` (see the module)."""
    spec = CacheSpec(str(Path(folder).resolve()), fresh)
    _CURRENT.append(spec)
    try:
        yield spec
    finally:
        _CURRENT.pop()


def current() -> CacheSpec | None:
    """The cache of the enclosing :func:`resumable` block, or None outside one."""
    return _CURRENT[-1]


def _compute(source: str, fn: Callable[..., Any], args: tuple, thunk: Callable[[], Any]) -> Any:
    """The stored function: ``source``, ``fn`` and ``args`` make the key; ``thunk`` runs it."""
    stop = os.environ.get(STOP_AFTER)
    if stop is not None and COMPUTED[0] >= int(stop):
        raise StoppedForTestError(f"{STOP_AFTER}={stop}: stopped after {COMPUTED[0]} tasks")
    COMPUTED[0] += 1
    return thunk()


def cached_call(spec: CacheSpec | None, fn: Callable[..., Any], args: tuple,
                thunk: Callable[[], Any]) -> Any:  # fmt: skip
    """``thunk()``, the result of the task ``fn(*args)``: taken from ``spec``'s cache when it
    holds it, else computed (and stored when ``spec`` is set)."""
    if spec is None:
        return _compute("", fn, args, thunk)
    from joblib import Memory

    stored = Memory(spec.folder, verbose=0).cache(_compute, ignore=["thunk"])
    if spec.fresh:
        return stored.call(source_hash(), fn, args, thunk)[0]
    return stored(source_hash(), fn, args, thunk)
