"""Long runs resume: a run stopped after k of its n tasks (the test-only hook
``SEG_ENV_TEST_STOP_AFTER``) computes only the n - k left when restarted, and writes what an
uninterrupted run writes, byte for byte."""

from __future__ import annotations

from pathlib import Path

import pytest

from seg_env import cache
from seg_env.agents.cli import run_benchmark
from seg_env.envs.registry import ENV_IDS
from seg_env.lab.reproduce import reproduce


def reproduce_small(out: Path) -> None:
    reproduce(["fig14", "fig15"], 16, 8, out)


def benchmark_small(out: Path) -> None:
    run_benchmark(ENV_IDS[0], ["uniform", "inverse"], list(range(10_000, 10_016)), 4, out)


def files(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}  # fmt: skip


def computed(run, out: Path, store: Path, fresh: bool = False) -> int:
    cache.COMPUTED[0] = 0
    with cache.resumable(fresh=fresh, folder=store):
        run(out)
    return cache.COMPUTED[0]


@pytest.mark.parametrize("run", [reproduce_small, benchmark_small], ids=["reproduce", "benchmark"])
def test_a_stopped_run_resumes_where_it_stopped(run, tmp_path, monkeypatch):
    n = computed(run, tmp_path / "whole", tmp_path / "cache_whole")
    assert n >= 4, f"only {n} tasks: too small a run to stop in the middle"
    assert computed(run, tmp_path / "again", tmp_path / "cache_whole") == 0  # all kept
    k = n // 2
    monkeypatch.setenv(cache.STOP_AFTER, str(k))
    with pytest.raises(cache.StoppedForTestError):
        computed(run, tmp_path / "resumed", tmp_path / "cache_part")
    monkeypatch.delenv(cache.STOP_AFTER)
    assert computed(run, tmp_path / "resumed", tmp_path / "cache_part") == n - k
    assert files(tmp_path / "resumed") == files(tmp_path / "whole")
    assert files(tmp_path / "again") == files(tmp_path / "whole")
    # --fresh computes everything again, and gives the same files
    assert computed(run, tmp_path / "fresh", tmp_path / "cache_part", fresh=True) == n
    assert files(tmp_path / "fresh") == files(tmp_path / "whole")


def test_the_key_follows_the_sources(tmp_path, monkeypatch):
    before = cache.source_hash()
    assert before == cache.source_hash()
    monkeypatch.setenv("SEG_ENV_SCENARIOS", str(tmp_path))
    (tmp_path / "extra.yaml").write_text("name: extra\n")
    assert cache.source_hash() != before  # a user's scenario file is an input too
