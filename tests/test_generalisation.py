"""`make generalisation` on a tiny run: both conditions trained, every split scored, the
section written into its file (and kept by `make baselines`), and a second run taken from the
cache."""

from pathlib import Path

import pytest
import yaml

from seg_env import cache
from seg_env.agents import generalisation, harness, report

SUITE = {"description": "tiny", "task": "mixing", "train": {"seeds": [90000, 90999]},
         "validation": {"seeds": [91000, 91009]},
         "test": {"unzip": {"seeds": [91010, 91019],
                            "randomize": {"dynamics": {"fall": {"fixed": "unzip"}}}}}}  # fmt: skip


def tiny_config(tmp_path: Path) -> Path:
    suite = tmp_path / "tiny.yaml"
    suite.write_text(yaml.safe_dump(SUITE))
    config = yaml.safe_load(generalisation.CONFIG.read_text())
    config.update(suites=[str(suite)], training_seeds=[0], env_seed=90000, timesteps=256)
    config["evaluation"] = {"seeds": 2, "max_cycles": 4, "schedules": ["uniform"], "mpc_k": 2,
                            "mpc_h": 2}  # fmt: skip
    path = tmp_path / "generalisation.yaml"
    path.write_text(yaml.safe_dump(config))
    return path


def test_a_tiny_run_writes_the_section_and_resumes(tmp_path, capsys):
    doc = tmp_path / "benchmarks.md"
    doc.write_text("# Benchmarks\n\nthe baselines' text\n\n## Generalisation\n\nold section\n")
    config = tiny_config(tmp_path)
    argv = ["--config", str(config), "--runs", str(tmp_path / "runs" / "g"), "--doc", str(doc),
            "--threads", "1"]  # fmt: skip
    cache.COMPUTED[0] = 0
    generalisation.main(argv)
    first = cache.COMPUTED[0]
    text = doc.read_text()
    assert text.startswith("# Benchmarks\n\nthe baselines' text\n\n## Generalisation\n")
    assert "old section" not in text and text.count("## Generalisation") == 1
    for name in ("nominal", "randomised"):  # each condition trained with its own rules
        saved = yaml.safe_load((tmp_path / "runs" / "g" / f"ppo_{name}_s0" / "config.yml")
                               .read_text())  # fmt: skip
        assert saved["env_seed"] == 90000
        assert ("randomize" in saved["env_kwargs"]) == (name == "randomised")
    # the table's numbers are the episodes' (random 0, the clairvoyant mpc 1 on each split)
    for split in ("train", "validation", "unzip"):
        episodes = harness.read_episodes(tmp_path / "runs" / "g" / "suites" / "tiny" / split
                                         / "episodes.csv")  # fmt: skip
        mean = {p: sum(e.episode_return for e in episodes if e.policy == p) / 2
                for p in {e.policy for e in episodes}}  # fmt: skip
        oracle = next(v for k, v in mean.items() if k.startswith("mpc:clairvoyant"))
        score = (mean["ppo:ppo_nominal_s0"] - mean["random"]) / (oracle - mean["random"])
        row = next(line for line in text.splitlines() if line.startswith(f"| `{split}` |"))
        assert row.split(" | ")[2] == f"{score:.2f}"
    assert "What the numbers show:" in text and "`tiny` / `unzip`: randomisation" in text
    # a second run takes every training and benchmark task from the cache
    cache.COMPUTED[0] = 0
    generalisation.main(argv)
    assert first > 0 and cache.COMPUTED[0] == 0
    assert doc.read_text().split("### Suite")[1:] == text.split("### Suite")[1:]  # not the times
    capsys.readouterr()


def test_an_interrupted_run_goes_on_where_it_stopped(tmp_path, monkeypatch, capsys):
    config = tiny_config(tmp_path)
    argv = ["--config", str(config), "--runs", str(tmp_path / "runs" / "g"), "--doc",
            str(tmp_path / "b.md"), "--threads", "1"]  # fmt: skip
    monkeypatch.setenv(cache.STOP_AFTER, "3")  # two trainings and one benchmark task
    cache.COMPUTED[0] = 0
    with pytest.raises(cache.StoppedForTestError):
        generalisation.main(argv)
    assert not (tmp_path / "b.md").exists()
    monkeypatch.delenv(cache.STOP_AFTER)
    cache.COMPUTED[0] = 0
    generalisation.main(argv)
    resumed = cache.COMPUTED[0]
    fresh = ["--config", str(config), "--runs", str(tmp_path / "runs2" / "g"), "--doc",
             str(tmp_path / "b2.md"), "--threads", "1"]  # fmt: skip
    cache.COMPUTED[0] = 0
    generalisation.main(fresh)  # the same run in one go, from an empty cache
    assert resumed == cache.COMPUTED[0] - 3
    assert (tmp_path / "b.md").read_text().split("### Suite")[1:] == (
        (tmp_path / "b2.md").read_text().split("### Suite")[1:])  # fmt: skip
    capsys.readouterr()


def test_make_baselines_keeps_the_section(tmp_path):
    doc = tmp_path / "benchmarks.md"
    doc.write_text("# old baselines\n\n## Generalisation\n\nthe section\n")
    assert report.kept_generalisation("# new baselines\n", doc) == (
        "# new baselines\n\n## Generalisation\n\nthe section\n")  # fmt: skip
    assert report.kept_generalisation("# new\n", tmp_path / "none.md") == "# new\n"


@pytest.mark.parametrize(
    ("change", "named"),
    [({"colour": 1}, "keys"), ({"task": "sorting"}, "task"),
     ({"conditions": {"only": {}}}, "conditions"),
     ({"conditions": {"a": {}, "b": {"rules": 1}}}, "conditions.b"),
     ({"evaluation": {"seeds": 2}}, "evaluation"), ({"training_seeds": []}, "training_seeds")],
)  # fmt: skip
def test_a_bad_config_is_an_error_that_names_it(tmp_path, change, named):
    config = yaml.safe_load(generalisation.CONFIG.read_text())
    config.update(change)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(config))
    with pytest.raises(ValueError, match=named):
        generalisation.load_config(path)
