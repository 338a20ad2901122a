"""The wheel works anywhere: built from the repo, installed (not editable) into a fresh virtual
environment, and run from an empty folder, it makes every env, simulates, and replays a
shipped model, all from its own package data.

Dependencies come from the project's virtual environment (a ``.pth`` line adds its
site-packages after the fresh one's, without processing its ``.pth`` files, so the editable
install of the source tree is not seen); the test asserts that ``seg_env`` is imported from the
fresh environment's site-packages.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import textwrap
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

CHECK = textwrap.dedent(
    """
    import sys, sysconfig
    from pathlib import Path
    import numpy as np, gymnasium as gym, yaml
    import seg_env
    from seg_env import ENV_IDS
    site = Path(sysconfig.get_paths()["purelib"]).resolve()
    assert Path(seg_env.__file__).resolve().is_relative_to(site), (seg_env.__file__, site)
    for env_id in ENV_IDS:
        env = gym.make(env_id)
        env.reset(seed=0)
        for _ in range(10):
            env.step(env.action_space.sample())
        env.close()
    from seg_env.agents.cli import policy_task
    from seg_env.agents.ppo import shipped_models
    folder = shipped_models()["ppo-mixing-s0"]
    assert Path(folder).resolve().is_relative_to(site), folder
    record = yaml.safe_load((folder / "record.yml").read_text())
    (episode,) = policy_task("ppo-mixing-s0", record["env"], record["seeds"][:1],
                             record["max_cycles"])
    assert np.isclose(episode.episode_return, record["returns"][0], rtol=1e-6, atol=1e-6), (
        episode.episode_return, record["returns"][0])
    print("OK", seg_env.__file__)
    """
)


def run(cmd: list[str], cwd: Path, env: dict[str, str] | None = None) -> str:
    done = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, f"{cmd} failed ({done.returncode}):\n{done.stdout}\n{done.stderr}"
    return done.stdout


@pytest.mark.slow
def test_the_wheel_installs_and_runs_from_an_empty_folder(tmp_path: Path) -> None:
    dist = tmp_path / "dist"
    source = tmp_path / "source"  # a copy: setuptools' build/ folder stays out of the checkout
    shutil.copytree(ROOT, source, ignore=shutil.ignore_patterns(
        ".git", ".venv", "runs", "build", "dist", "*.egg-info", "__pycache__", "docs"))  # fmt: skip
    run([sys.executable, "-m", "pip", "wheel", str(source), "--no-deps", "--no-build-isolation",
         "--no-index", "-q", "-w", str(dist)], cwd=tmp_path)  # fmt: skip
    (wheel,) = dist.glob("seg_env-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    tops = {n.split("/")[0] for n in names}
    assert tops == {"seg_env", f"{wheel.name.split('-')[0]}-{wheel.name.split('-')[1]}.dist-info"}
    for data in ("seg_env/configs/scenarios/mixing_medium.yaml", "seg_env/configs/agents/ppo.yml",
                 "seg_env/configs/agents/tuned_schedules.yaml",
                 "seg_env/agents/models/ppo-mixing-s0/model.zip"):  # fmt: skip
        assert data in names, f"{data} is not in the wheel"

    venv = tmp_path / "venv"
    run([sys.executable, "-m", "venv", "--without-pip", str(venv)], cwd=tmp_path)
    python = venv / "bin" / "python"
    purelib = "import sysconfig; print(sysconfig.get_paths()['purelib'])"
    site = Path(run([str(python), "-c", purelib], cwd=tmp_path).strip())
    (site / "project_deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    run([sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps",
         "--no-index", "-q", str(wheel)], cwd=tmp_path)  # fmt: skip

    empty = tmp_path / "empty"
    empty.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "SEG_ENV_SCENARIOS")}
    env["SEG_ENV_HOME"] = str(tmp_path / "home")
    assert "OK" in run([str(python), "-c", CHECK], cwd=empty, env=env)
    out = run([str(venv / "bin" / "seg-env"), "simulate", "--cycles", "5"], cwd=empty, env=env)
    assert "T_all" in out
    assert list((empty / "runs").iterdir()), "simulate wrote nothing"
