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
    instance (default: the machine's cores); ``threads``: numba and torch threads per task."""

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
        sys.modules["torch"].set_num_threads(threads)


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
        if torch is not None and torch_threads is not None:
            torch.set_num_threads(torch_threads)
        _THREADS.clear()


def call_task(fn: Callable[..., Any], args: tuple, threads: int, in_worker: bool) -> Any:
    """One task: the thread counts, then ``fn(*args)``. In a Ray worker, the test-only
    :data:`KILL_HOOK` may kill the process first."""
    if in_worker:
        marker = os.environ.get(KILL_HOOK)
        if marker:
            try:
                os.remove(marker)  # exactly one task wins the removal
            except FileNotFoundError:
                pass
            else:
                os._exit(1)
    set_threads(threads)
    return fn(*args)


def run_tasks(fn: Callable[..., Any], tasks: Sequence[tuple], backend: Backend = LOCAL,
              desc: str = "tasks") -> list[Any]:  # fmt: skip
    """``[fn(*task) for task in tasks]`` on ``backend``, in task order, with a progress bar
    that counts finished tasks (shown on a terminal). ``fn`` must be importable by name (a
    module-level function) for Ray."""
    from tqdm import tqdm

    tasks = list(tasks)
    if backend.kind == "local":
        out = []
        with kept_threads(), tqdm(total=len(tasks), desc=desc, unit="task", disable=None,
                                  leave=False) as bar:  # fmt: skip
            for task in tasks:
                out.append(call_task(fn, task, backend.threads, False))
                bar.update()
        return out
    ray = connect(backend)
    remote = ray.remote(num_cpus=backend.threads, max_retries=MAX_RETRIES)(call_task)
    refs = [remote.remote(fn, task, backend.threads, True) for task in tasks]
    index = {ref: i for i, ref in enumerate(refs)}
    results: list[Any] = [None] * len(refs)
    pending = list(refs)
    with tqdm(total=len(refs), desc=desc, unit="task", disable=None, leave=False) as bar:
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                results[index[ref]] = ray.get(ref)
                bar.update()
    return results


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
    if current().kind == "local":  # the same calls, without the task machinery
        return [fn(s) for s in seeds]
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
                        help="where the tasks run (default local: this process)")  # fmt: skip
    parser.add_argument(
        "--address",
        help="ray only: 'auto' (the cluster `ray start` made "
        "here) or host:port; default: a new local instance, on 127.0.0.1",
    )


def from_args(args: Any) -> Backend:
    """The :class:`Backend` of parsed :func:`add_options` flags."""
    return Backend(args.backend, args.address)


# ---------------------------------------------------------------- Ray


def connect(backend: Backend) -> Any:
    """``ray``, initialised for ``backend`` (once per process); a ``ValueError`` that names the
    address when no cluster answers there."""
    if backend.address not in (None, "auto"):
        check_reachable(backend.address)
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")  # no usage reports leave the machine
    if backend.address is None:
        loopback_only()
    try:
        import ray
    except ImportError:
        raise ValueError("--backend: got 'ray', which is not installed "
                         "(pip install 'seg_env[ray]')") from None  # fmt: skip
    if ray.is_initialized():
        return ray
    kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False,
                              "logging_level": "warning", "configure_logging": True}  # fmt: skip
    if backend.address is None:
        kwargs["num_cpus"] = backend.num_cpus or os.cpu_count() or 1
        kwargs["_node_ip_address"] = "127.0.0.1"
    else:
        kwargs["address"] = backend.address
    try:
        ray.init(**kwargs)
    except Exception as err:  # ConnectionError, RuntimeError, ValueError from ray.init
        label = backend.address or "a new local instance"
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise ValueError(f"--address: got {label!r}, cannot start or join Ray there: "
                         f"{first}") from None  # fmt: skip
    return ray


def loopback_only() -> None:
    """Make a new local Ray instance take 127.0.0.1 as its node address, so that its servers
    listen on the loopback address only: Ray otherwise swaps a loopback node address for the
    machine's own (``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0`` is its switch for that, read at
    import; the module constant is set too in case ray is already imported)."""
    os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
    if "ray" in sys.modules:
        from ray._private import ray_constants

        ray_constants.ENABLE_RAY_CLUSTER = False


def check_reachable(address: str) -> None:
    """A ``ValueError`` naming ``address`` unless something listens at its host and port."""
    text = address.removeprefix("ray://")
    host, _, port = text.rpartition(":")
    if not host or not port.isdigit():
        raise ValueError(f"--address: got {address!r}, expected 'auto' or 'host:port'")
    try:
        with socket.create_connection((host, int(port)), timeout=CONNECT_TIMEOUT):
            pass
    except OSError as err:
        reason = err.strerror or type(err).__name__
        raise ValueError(f"--address: got {address!r}, no Ray cluster answers there "
                         f"({reason})") from None  # fmt: skip


def shutdown() -> None:
    """Stop this process's Ray connection (and a local instance it started), if any."""
    if "ray" in sys.modules and sys.modules["ray"].is_initialized():
        sys.modules["ray"].shutdown()
