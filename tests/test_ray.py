"""The Ray backend, on a local instance of 2 CPUs on the loopback address that this
module starts and stops: the same files as the local backend bit for bit, a Ray Tune sweep,
the retry of a task whose worker died, and the error for an unreachable address.

Deselect with ``-m "not ray"``.
"""

from __future__ import annotations

import filecmp
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

ray = pytest.importorskip("ray", reason="the ray extra (make install installs it)")

from seg_env import backend  # noqa: E402
from seg_env.agents.cli import run_benchmark  # noqa: E402
from seg_env.agents.sweep import load_sweep, run_sweep  # noqa: E402
from seg_env.backend import KILL_HOOK, Backend  # noqa: E402

pytestmark = pytest.mark.ray

MIXING = "seg_env/VibratoryMixing-v1"
SEEDS = list(range(10_000, 10_012))  # two tasks per policy: 8 seeds and 4


def listening() -> set[tuple[str, str]]:
    """The machine's listening TCP sockets, ``(family, local address)`` in /proc's hex."""
    out = set()
    for family in ("tcp", "tcp6"):
        path = Path("/proc/net") / family
        if path.exists():
            for line in path.read_text().splitlines()[1:]:
                fields = line.split()
                if fields[3] == "0A":  # LISTEN
                    out.add((family, fields[1]))
    return out


def is_loopback(family: str, address: str) -> bool:
    ip = address.split(":")[0]
    if family == "tcp":
        return ip[-2:] == "7F"  # little-endian: 127.x.x.x
    return ip == "00000000000000000000000001000000" or (  # ::1, or ::ffff:127.x.x.x
        ip.startswith("0000000000000000FFFF0000") and ip[-2:] == "7F")  # fmt: skip


@pytest.fixture(scope="module")
def on_ray(tmp_path_factory):
    """A local Ray instance, 2 CPUs, node address 127.0.0.1; the kill hook armed (it fires
    only while its file exists); the sockets it opened to listen."""
    hook = tmp_path_factory.mktemp("hook") / "kill-once"
    os.environ[KILL_HOOK] = str(hook)  # the workers inherit it from the instance
    on = Backend("ray", num_cpus=2)
    before = listening()
    backend.connect(on)
    ray.get(ray.remote(lambda: 1).remote())  # a worker up, listening too
    opened = listening() - before
    yield on, hook, opened
    backend.shutdown()
    os.environ.pop(KILL_HOOK, None)


def test_the_local_instance_listens_on_loopback_only(on_ray):
    _, _, opened = on_ray
    nodes = ray.nodes()
    assert len(nodes) == 1
    assert nodes[0]["NodeManagerAddress"] == "127.0.0.1"
    assert ray.cluster_resources()["CPU"] == 2
    assert len(opened) >= 3, "Ray's servers (GCS, raylet, worker) should be listening"
    public = [a for a in opened if not is_loopback(*a)]
    assert not public, f"listening beyond loopback: {public}"


def test_ray_benchmark_equals_local_bit_for_bit(on_ray, tmp_path):
    on, _, _ = on_ray
    policies = ["uniform", "random", "feedback"]
    local_rows, _ = run_benchmark(MIXING, policies, SEEDS, 30, tmp_path / "local")
    ray_rows, _ = run_benchmark(MIXING, policies, SEEDS, 30, tmp_path / "ray", on)
    assert local_rows == ray_rows
    for name in ("episodes.csv", "summary.md"):
        assert filecmp.cmp(tmp_path / "local" / name, tmp_path / "ray" / name, shallow=False)


def test_a_killed_worker_is_retried_and_nothing_is_lost_or_doubled(on_ray, tmp_path):
    on, hook, _ = on_ray
    hook.write_text("")
    run_benchmark(MIXING, ["uniform", "random"], SEEDS, 20, tmp_path / "ray", on)
    assert not hook.exists(), "the hook did not fire: no worker was killed"
    run_benchmark(MIXING, ["uniform", "random"], SEEDS, 20, tmp_path / "local")
    rows = (tmp_path / "ray" / "episodes.csv").read_text().splitlines()
    assert len(rows) == 1 + 2 * len(SEEDS)  # each (policy, seed) once
    assert filecmp.cmp(tmp_path / "local" / "episodes.csv", tmp_path / "ray" / "episodes.csv",
                       shallow=False)  # fmt: skip


def test_ray_reproduce_equals_local(on_ray, tmp_path):
    from seg_env.lab.reproduce import reproduce

    on, _, _ = on_ray
    reproduce(["fig14"], 12, 20, tmp_path / "local")  # two tasks per map: 8 seeds and 4
    with backend.use(on):
        reproduce(["fig14"], 12, 20, tmp_path / "ray")
    assert filecmp.cmp(tmp_path / "local" / "reproduction.md", tmp_path / "ray" / "reproduction.md",
                       shallow=False)  # fmt: skip
    for image in (tmp_path / "local" / "images").iterdir():
        assert filecmp.cmp(image, tmp_path / "ray" / "images" / image.name, shallow=False)


def test_a_tune_sweep_rescores_no_worse_than_its_start(on_ray, tmp_path):
    """Eight trials on Ray Tune; one trial's worker is killed (the hook) and retried."""
    on, hook, _ = on_ray
    hook.write_text("")
    cfg = load_sweep({
        "name": "inverse_test", "env": MIXING, "schedule": "inverse",
        "params": {"wall": {"low": 0.0, "high": 5.0}, "centre": {"low": 0.0, "high": 5.0}},
        "start": {"wall": 5.0, "centre": 0.0}, "trials": 8,
        "tuning_seeds": {"first": 20_000, "count": 8},
        "rescore_seeds": {"first": 30_000, "count": 8}, "max_cycles": 30,
    })  # fmt: skip
    schedules = tmp_path / "tuned.yaml"
    result, written = run_sweep(cfg, tmp_path / "out", on, schedules)
    assert len(result.trials) == 8
    assert result.trials[0][0] == cfg.start  # the starting point is trial 0
    assert result.rescore_best[0] >= result.rescore_start[0]
    assert all(p.exists() for p in written)
    assert "inverse_test:" in schedules.read_text()
    assert not hook.exists(), "the hook did not fire: no trial's worker was killed"


def closed_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def test_an_unreachable_address_is_a_one_line_error_and_writes_nothing(tmp_path):
    address = f"127.0.0.1:{closed_port()}"
    out = tmp_path / "bench"
    start = time.monotonic()
    done = subprocess.run(
        [sys.executable, "-m", "seg_env.cli", "benchmark", "--backend", "ray", "--address",
         address, "--out", str(out), "--max-cycles", "5"],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert time.monotonic() - start < 30
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and address in lines[0], done.stderr
    assert not out.exists()


def test_an_address_that_listens_but_is_not_ray_fails_within_30_s(tmp_path):
    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen(8)  # accepts connections, never answers
        address = f"127.0.0.1:{server.getsockname()[1]}"
        start = time.monotonic()
        done = subprocess.run(
            [sys.executable, "-m", "seg_env.cli", "benchmark", "--backend", "ray",
             "--address", address, "--out", str(tmp_path / "b"), "--max-cycles", "5"],
            capture_output=True, text=True, timeout=60,
        )  # fmt: skip
    assert time.monotonic() - start < 30
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1 and address in lines[0], done.stderr
    assert not (tmp_path / "b").exists()


def test_the_bundled_sweep_config_loads_and_unknown_keys_are_named(tmp_path):
    root = Path(__file__).resolve().parent.parent
    cfg = load_sweep(root / "configs" / "sweeps" / "inverse.yaml")
    assert cfg.schedule == "inverse" and set(cfg.params) == {"wall", "centre"}
    bad = tmp_path / "bad.yaml"
    bad.write_text((root / "configs" / "sweeps" / "inverse.yaml").read_text() + "trails: 3\n")
    with pytest.raises(ValueError, match="trails"):
        load_sweep(bad)
    overlap = (root / "configs" / "sweeps" / "inverse.yaml").read_text().replace(
        "first: 20000", "first: 10000")  # fmt: skip
    bad.write_text(overlap)
    with pytest.raises(ValueError, match="tuning_seeds"):
        load_sweep(bad)
