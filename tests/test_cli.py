import subprocess
import sys

from seg_env import __version__


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "seg_env.cli", *args], capture_output=True, text=True, timeout=120
    )


def test_version():
    out = run("--version")
    assert out.returncode == 0 and __version__ in out.stdout


def test_scenarios_lists_the_bundled_scenarios():
    out = run("scenarios")
    assert out.returncode == 0
    assert "fig14_medium" in out.stdout and "pile_small" in out.stdout
