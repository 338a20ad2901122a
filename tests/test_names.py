"""Things are named by what they are, not by the stage of the work that made them: outside
docs/history.md and CHANGELOG.md no tracked file, in its path or its text, refers to an issue
number, a "round N" or a "rules part N"."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
EXEMPT = {"docs/history.md", "CHANGELOG.md", "tests/test_names.py"}
PATTERNS = {
    "an issue number": re.compile(r"(?<![\w&/])#\d+\b(?![0-9a-fA-F])"),
    "issue N": re.compile(r"\bissues?\s+#?\d+", re.IGNORECASE),
    "round N": re.compile(r"(?<![a-z])round[ _-]?\d", re.IGNORECASE),
    "rules part N": re.compile(r"\brules,?\s+part\s+\d", re.IGNORECASE),
}


def tracked() -> list[str]:
    out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True)
    return [p for p in out.stdout.decode().split("\0") if p]


def offences(name: str, text: str) -> list[str]:
    return [f"{name}:{text.count(chr(10), 0, m.start()) + 1}: {what}: {m.group(0)!r}"
            for what, pattern in PATTERNS.items() for m in pattern.finditer(text)]  # fmt: skip


def test_the_patterns_catch_process_words():
    for bad in ("see #15", "issue 11", "Issue #3", "round 1's cap", "ROUND1_MAX_SPEED",
                "kernels_round1.py", "round-2", "engine rules part 3"):  # fmt: skip
        assert offences("x", bad), bad
    for fine in ("around 10 rows", "color #1f77b4", "rounds 7", "part of the bed", "&#8212;"):
        assert not offences("x", fine), fine


@pytest.mark.skipif(not (ROOT / ".git").exists(), reason="needs the git checkout")
def test_no_tracked_file_uses_process_words():
    found = []
    for name in tracked():
        if name in EXEMPT:
            continue
        found += offences("path " + name, name)
        path = ROOT / name
        if not path.is_file():
            continue
        data = path.read_bytes()
        if b"\0" in data[:8192]:  # binary (models, pictures)
            continue
        found += offences(name, data.decode("utf-8", errors="replace"))
    assert not found, "process words instead of names:\n" + "\n".join(found[:40])
