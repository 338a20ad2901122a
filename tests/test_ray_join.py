"""Joining a running cluster: `ray start --head` on the loopback address, then
`seg-env benchmark --backend ray --address HOST:PORT` gives the local backend's files.
Runs after tests/test_ray.py has stopped its own instance; `ray stop` ends the cluster."""

from __future__ import annotations

import filecmp
import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("ray", reason="the ray extra (make install installs it)")

pytestmark = pytest.mark.ray

RAY = Path(sys.executable).parent / "ray"


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def seg_env(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "seg_env.cli", *args], capture_output=True,
                          text=True, timeout=300)  # fmt: skip


def test_benchmark_on_a_joined_loopback_cluster_equals_local(tmp_path):
    port = free_port()
    env = {**os.environ, "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0", "RAY_USAGE_STATS_ENABLED": "0"}
    started = subprocess.run(
        [str(RAY), "start", "--head", "--node-ip-address", "127.0.0.1", "--port", str(port),
         "--num-cpus", "2", "--include-dashboard", "false", "--disable-usage-stats"],
        capture_output=True, text=True, timeout=120, env=env,
    )  # fmt: skip
    assert started.returncode == 0, started.stderr[-2000:]
    try:
        common = ["benchmark", "--env", "seg_env/VibratorySeparation-v1", "--policies",
                  "uniform", "random", "--seeds", "12", "--max-cycles", "20"]  # fmt: skip
        joined = seg_env(*common, "--backend", "ray", "--address", f"127.0.0.1:{port}",
                         "--out", str(tmp_path / "ray"))  # fmt: skip
        assert joined.returncode == 0, joined.stderr[-2000:]
        local = seg_env(*common, "--out", str(tmp_path / "local"))
        assert local.returncode == 0, local.stderr[-2000:]
        for name in ("episodes.csv", "summary.md"):
            assert filecmp.cmp(tmp_path / "local" / name, tmp_path / "ray" / name,
                               shallow=False), name  # fmt: skip
    finally:
        subprocess.run([str(RAY), "stop", "--force"], capture_output=True, timeout=120, env=env)
