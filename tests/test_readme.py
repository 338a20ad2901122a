"""The README is for users: short, its first screen says what the project is, and its Python
example runs as written. docs/model.md stays a specification."""

import re
from pathlib import Path

import gymnasium as gym

from seg_env import ENV_IDS

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
README_CEILING = 200  # lines; the README aims at 160 and each later addition is bounded
MODEL_CEILING = 600


def test_readme_python_examples_run():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert len(blocks) == 2, "README has two Python examples: the envs, and randomised rules"
    assert all(len(b.splitlines()) <= 20 for b in blocks)
    namespace: dict = {}
    exec(compile(blocks[0], str(README), "exec"), namespace)
    assert namespace["sim"].cycle == 41
    assert namespace["env"].observation_space.contains(namespace["obs"])
    assert namespace["batch"].shape[0] == 8
    randomized: dict = {}
    exec(compile(blocks[1], str(README), "exec"), randomized)
    falls = randomized["info"]["randomized"]["dynamics"]["fall"]
    assert len(falls) == 4 and set(falls) <= {"rigid", "unzip"}
    assert randomized["envs"].unwrapped.beds.rules(0)[0].fall == falls[0]


def test_readme_is_short_and_its_first_screen_has_what_a_user_needs():
    lines = README.read_text().splitlines()
    assert len(lines) <= README_CEILING, f"README has {len(lines)} lines"
    first = "\n".join(lines[:40])
    assert re.search(r"!\[[^\]]*\]\(docs/images/[^)]+\.(png|gif)\)", first), "no picture"
    assert "make demo" in first and "make test" in first
    for env_id in ENV_IDS:
        assert f"`{env_id}`" in first, f"{env_id} is not in the first screen's table"
    header = next(line for line in lines[:40] if line.startswith("| id |"))
    for column in ("observation", "action", "reward", "episode end", "version"):
        assert column in header


def test_readme_pictures_and_links_exist():
    text = README.read_text()
    for target in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", text):
        if not target.startswith("http"):
            assert (ROOT / target).exists(), f"README links to missing {target}"
    for env_id in ENV_IDS:
        gym.spec(env_id)  # the table's ids are registered


def test_model_md_is_a_specification_of_bounded_length():
    lines = (ROOT / "docs" / "model.md").read_text().splitlines()
    assert len(lines) <= MODEL_CEILING, f"docs/model.md has {len(lines)} lines"
