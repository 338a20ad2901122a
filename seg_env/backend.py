"""Where a sweep's tasks run: in this process (``local``, the default) or on Ray (``ray``).

A sweep (a benchmark, the reproduction report, a schedule search) is cut into *tasks*: a task
is one function called on one chunk of seeds, for instance one policy on 8 evaluation seeds in
one native vector env. The chunks are cut by :func:`chunks` with a fixed size, whatever the
number of workers, and :func:`run_tasks` returns the results in task order, not in the order
the tasks finish, so both backends write the same files bit for bit. Both set the same thread
counts in every task (:func:`set_threads`: numba and, once imported, torch).

``ray`` starts a local instance by default (its node address, and so every server it starts,
on the loopback address 127.0.0.1, usage reporting off), or joins a cluster: ``address="auto"``
(the one ``ray start`` left on this machine) or ``"host:port"``. A task whose worker dies is
retried by Ray (``max_retries``); its result is taken once, from the attempt that finished.
"""

from __future__ import annotations

import contextlib
import os
import socket
import sys
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

from seg_env import progress
from seg_env.cache import CacheSpec, cached_call
from seg_env.cache import current as current_cache

BACKENDS = ("local", "ray")
#: Seeds per task: a fixed cut, so that batched inference sees the same batches anywhere.
TASK_SEEDS = 8
#: Retries of a task whose worker died (Ray's ``max_retries``).
MAX_RETRIES = 3
#: Test-only hook: when the file this names exists, the first Ray task to remove it kills its
#: own worker process (the retry test). Never set outside tests.
KILL_HOOK = "SEG_ENV_TEST_KILL_FILE"
#: Seconds to wait for a cluster's address to answer before giving up.
CONNECT_TIMEOUT = 10.0


@dataclass(frozen=True)
class Backend:
    """``kind``: ``local`` or ``ray``; ``address``: ``None`` (a new local Ray instance),
    ``"auto"`` or ``"host:port"`` of a running cluster; ``num_cpus``: the size of a new local
    Ray instance (default: the machine's cores), or for ``local`` the worker processes (default
    none: the tasks run in this process); ``threads``: numba and torch threads per task."""

    kind: str = "local"
    address: str | None = None
    num_cpus: int | None = None
    threads: int = 1

    def __post_init__(self) -> None:
        if self.kind not in BACKENDS:
            raise ValueError(f"--backend: got {self.kind!r}, expected one of {list(BACKENDS)}")
        if self.address is not None and self.kind != "ray":
            raise ValueError(f"--address: got {self.address!r}, which needs --backend ray")
        if not isinstance(self.threads, int) or self.threads < 1:
            raise ValueError(f"threads: got {self.threads!r}, expected a positive integer")
        if self.num_cpus is not None and (not isinstance(self.num_cpus, int) or self.num_cpus < 1):
            raise ValueError(f"num_cpus: got {self.num_cpus!r}, expected a positive integer")


LOCAL = Backend()


def chunks(seeds: Sequence[int], size: int = TASK_SEEDS) -> list[list[int]]:
    """``seeds`` cut into consecutive chunks of ``size`` (the last may be shorter)."""
    if size < 1:
        raise ValueError(f"size: got {size}, expected a positive integer")
    seeds = [int(s) for s in seeds]
    return [seeds[i : i + size] for i in range(0, len(seeds), size)]


_THREADS: list[int] = []  # the count the last task set, for set_threads(None)
_TORCH_DEFAULT: list[int] = []  # torch's own count, before a task first set it


def set_threads(threads: int | None = None) -> None:
    """numba's threads and, when torch is imported, torch's intra-op threads; ``None``: the
    count of the running task again (call it after a task imports torch)."""
    import numba

    if threads is None:
        if not _THREADS:
            return
        threads = _THREADS[-1]
    _THREADS[:] = [threads]
    numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    if "torch" in sys.modules:
        torch = sys.modules["torch"]
        if not _TORCH_DEFAULT:
            _TORCH_DEFAULT.append(torch.get_num_threads())
        torch.set_num_threads(threads)


@contextlib.contextmanager
def kept_threads() -> Iterator[None]:
    """Restore numba's and torch's thread counts on leaving: local tasks set their own, and
    the caller's (a PPO training after a benchmark, say) must not inherit them."""
    import numba

    numba_threads = numba.get_num_threads()
    torch = sys.modules.get("torch")
    torch_threads = torch.get_num_threads() if torch is not None else None
    try:
        yield
    finally:
        numba.set_num_threads(numba_threads)
        torch = sys.modules.get("torch")
        if torch is not None:  # imported inside a task: back to torch's own default
            restore = torch_threads if torch_threads is not None else next(
                iter(_TORCH_DEFAULT), None)  # fmt: skip
            if restore is not None:
                torch.set_num_threads(restore)
        _THREADS.clear()


def call_task(fn: Callable[..., Any], args: tuple, threads: int, in_worker: bool,
              cache: CacheSpec | None = None) -> Any:  # fmt: skip
    """One task: the thread counts, then ``fn(*args)``, or its result kept in ``cache``
    (:mod:`seg_env.cache`). In a Ray worker, the test-only :data:`KILL_HOOK` may kill the
    process first."""
    if in_worker:
        kill_hook()

    def thunk() -> Any:
        set_threads(threads)
        return fn(*args)

    return cached_call(cache, fn, args, thunk)


def kill_hook() -> None:
    """Test-only: kill this process when the file :data:`KILL_HOOK` names exists (the first
    caller to remove it wins). Only Ray workers call it."""
    marker = os.environ.get(KILL_HOOK)
    if marker:
        try:
            os.remove(marker)
        except FileNotFoundError:
            pass
        else:
            os._exit(1)


def run_tasks(fn: Callable[..., Any], tasks: Sequence[tuple], backend: Backend = LOCAL,
              desc: str = "tasks") -> list[Any]:  # fmt: skip
    """``[fn(*task) for task in tasks]`` on ``backend``, in task order, with a progress bar
    that counts finished tasks (shown on a terminal). ``fn`` must be importable by name (a
    module-level function) for Ray."""
    tasks = list(tasks)
    cache = current_cache()
    if backend.kind == "local" and (backend.num_cpus or 1) > 1:
        return _in_processes(fn, tasks, backend, cache, desc)
    if backend.kind == "local":
        out = []
        with kept_threads(), progress.bar(len(tasks), desc) as bar:
            for task in tasks:
                out.append(call_task(fn, task, backend.threads, False, cache))
                bar.update()
        return out
    ray = connect(backend)
    remote = ray.remote(num_cpus=backend.threads, max_retries=MAX_RETRIES)(call_task)
    refs = [remote.remote(fn, task, backend.threads, True, cache) for task in tasks]
    index = {ref: i for i, ref in enumerate(refs)}
    results: list[Any] = [None] * len(refs)
    pending = list(refs)
    with progress.bar(len(refs), desc) as bar:
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                results[index[ref]] = ray.get(ref)
                bar.update()
    return results


def _one_thread() -> None:
    """A worker process's numba threads: one (set before numba starts its threads; only in
    the workers, never in the process that calls the tasks)."""
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")


def _in_processes(fn: Callable[..., Any], tasks: list[tuple], backend: Backend,
                  cache: CacheSpec | None, desc: str) -> list[Any]:  # fmt: skip
    """:func:`run_tasks` in ``backend.num_cpus`` local worker processes, in task order."""
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=backend.num_cpus, initializer=_one_thread) as pool:
        futures = [pool.submit(call_task, fn, t, backend.threads, False, cache) for t in tasks]
        with progress.bar(len(futures), desc) as bar:
            out = []
            for future in futures:
                out.append(future.result())
                bar.update()
    return out


_CURRENT: list[Backend] = [LOCAL]


@contextlib.contextmanager
def use(backend: Backend) -> Iterator[Backend]:
    """Make ``backend`` the one :func:`map_seeds` uses, inside the ``with`` block."""
    _CURRENT.append(backend)
    try:
        yield backend
    finally:
        _CURRENT.pop()


def current() -> Backend:
    return _CURRENT[-1]


def map_seeds(fn: Callable[[int], Any], seeds: Sequence[int], size: int = TASK_SEEDS) -> list[Any]:
    """``[fn(seed) for seed in seeds]`` on the current backend (:func:`use`), one task per
    chunk of seeds; ``fn`` is a module-level function or a ``functools.partial`` of one."""
    tasks = [(fn, chunk) for chunk in chunks(seeds, size)]
    name = getattr(getattr(fn, "func", fn), "__name__", "runs")
    parts = run_tasks(seed_chunk, tasks, current(), desc=name)
    return [r for part in parts for r in part]


def seed_chunk(fn: Callable[[int], Any], seeds: list[int]) -> list[Any]:
    """One task of :func:`map_seeds`."""
    return [fn(s) for s in seeds]


def add_options(parser: Any) -> None:
    """``--backend`` and ``--address`` on an ``argparse`` parser (benchmark, reproduce, sweep)."""
    parser.add_argument("--backend", choices=BACKENDS, default="local",
                        help="where the tasks run: local (this machine) or ray")  # fmt: skip
    parser.add_argument(
        "--address",
        help="ray only: 'auto' (the cluster `ray start` made "
        "here) or host:port; unset: a new local instance, on 127.0.0.1",
    )


def from_args(args: Any) -> Backend:
    """The :class:`Backend` of parsed :func:`add_options` flags."""
    return Backend(args.backend, args.address)


# ---------------------------------------------------------------- Ray


_CONNECTED: list[tuple] = []  # (address, num_cpus) of the session connect() made


def connect(backend: Backend) -> Any:
    """``ray``, initialised for ``backend`` (once per process); a ``ValueError`` that names the
    address when no cluster answers there (within :data:`JOIN_TIMEOUT` seconds), or when
    this process is already connected to another one."""
    host = None
    if backend.address == "auto":
        found = auto_address()
        if found is not None:
            host, _ = check_reachable(found)
    elif backend.address is not None:
        host, _ = check_reachable(backend.address)
    if backend.address is None or is_loopback(host):
        loopback_only()  # else Ray swaps a loopback address for the machine's own
    if backend.address is None:
        os.environ["RAY_USAGE_STATS_ENABLED"] = "0"  # no usage reports leave the machine
    else:
        os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    try:
        import ray
    except ImportError:
        raise ValueError("--backend: got 'ray', which is not installed "
                         "(pip install 'seg_env[ray]')") from None  # fmt: skip
    wanted = (backend.address, backend.num_cpus)
    if ray.is_initialized():
        if _CONNECTED and _CONNECTED[0] != wanted:
            raise ValueError(f"--address: got {backend.address or 'a new local instance'!r} "
                             f"(num_cpus {backend.num_cpus}), but this process is already "
                             f"connected to {_CONNECTED[0][0] or 'a local instance'!r} "
                             f"(num_cpus {_CONNECTED[0][1]})")  # fmt: skip
        return ray  # this session, or one the caller's own ray.init made
    kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False,
                              "logging_level": "warning", "configure_logging": True}  # fmt: skip
    if backend.address is None:
        kwargs["num_cpus"] = backend.num_cpus or os.cpu_count() or 1
        kwargs["_node_ip_address"] = "127.0.0.1"
    else:
        kwargs["address"] = backend.address
        probe_join(backend.address)
    try:
        ray.init(**kwargs)
    except Exception as err:  # ConnectionError, RuntimeError, ValueError from ray.init
        raise join_error(backend.address, str(err) or type(err).__name__) from None
    _CONNECTED[:] = [wanted]
    return ray


#: Seconds a join may take before the address counts as unreachable.
JOIN_TIMEOUT = 20.0
_PROBE = """
import os, sys, warnings
warnings.simplefilter("ignore")
import ray
ray.init(address=sys.argv[1], include_dashboard=False, log_to_driver=False,
         logging_level="error")
ray.shutdown()
"""


def probe_join(address: str) -> None:
    """Join ``address`` once in a child process, with a deadline, so that an address where
    something listens but no Ray answers (or one that hangs) is a one-line error here rather
    than Ray's retries and logs in this process."""
    import subprocess

    try:
        done = subprocess.run([sys.executable, "-c", _PROBE, address], capture_output=True,
                              text=True, timeout=JOIN_TIMEOUT, env=os.environ.copy())  # fmt: skip
    except subprocess.TimeoutExpired:
        raise join_error(address, f"no answer within {JOIN_TIMEOUT:.0f} s") from None
    if done.returncode != 0:
        lines = [ln for ln in done.stderr.strip().splitlines() if "Error" in ln]
        raise join_error(address, lines[-1] if lines else f"exit code {done.returncode}")


def join_error(address: str | None, reason: str) -> ValueError:
    label = address or "a new local instance"
    first = reason.strip().splitlines()[0] if reason.strip() else "unknown"
    return ValueError(f"--address: got {label!r}, cannot start or join Ray there: {first}")


def auto_address() -> str | None:
    """The cluster ``auto`` joins (``RAY_ADDRESS``, else the one ``ray start`` left on this
    machine), or None when Ray finds none."""
    try:
        from ray._private.services import get_ray_address_from_environment

        found = get_ray_address_from_environment("auto", None)
    except Exception:  # no cluster: ray.init says so
        return None
    return None if found in (None, "auto") else str(found)


def is_loopback(host: str | None) -> bool:
    return host is not None and (host == "localhost" or host.startswith("127.") or host == "::1")


def loopback_only() -> None:
    """Make Ray keep a loopback node address (a new local instance, or a cluster joined on a
    loopback address), so that the servers it starts listen on the loopback address only:
    Ray otherwise swaps a loopback address for the machine's own
    (``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0`` is its switch for that, read at import; the
    module constant is set too in case ray is already imported)."""
    os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
    if "ray" in sys.modules:
        from ray._private import ray_constants

        ray_constants.ENABLE_RAY_CLUSTER = False


def check_reachable(address: str) -> tuple[str, int]:
    """``(host, port)`` of ``address``; a ``ValueError`` naming it unless it is
    ``[ray://]host:port`` (IPv6 in brackets) with a port in 1..65535 where something
    listens."""
    text = address.removeprefix("ray://")
    host, _, port = text.rpartition(":")
    host = host.removeprefix("[").removesuffix("]")
    if not host or not port.isdigit() or not 1 <= int(port) <= 65535:
        raise ValueError(f"--address: got {address!r}, expected 'auto' or 'host:port' (port "
                         "1..65535)")  # fmt: skip
    try:
        with socket.create_connection((host, int(port)), timeout=CONNECT_TIMEOUT):
            pass
    except OSError as err:
        reason = err.strerror or type(err).__name__
        raise ValueError(f"--address: got {address!r}, no Ray cluster answers there "
                         f"({reason})") from None  # fmt: skip
    return host, int(port)


def shutdown() -> None:
    """Stop this process's Ray connection (and a local instance it started), if any."""
    if "ray" in sys.modules and sys.modules["ray"].is_initialized():
        sys.modules["ray"].shutdown()
    _CONNECTED.clear()
