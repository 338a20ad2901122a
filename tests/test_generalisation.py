"""`make generalisation` on a tiny run: both conditions trained, every split scored, the
section written into its file (and kept by `make baselines`), and a second run taken from the
cache."""

import csv
import dataclasses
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
    [({"colour": 1}, "got keys"), ({"task": "sorting"}, "task"), ({"task": ["mixing"]}, "task"),
     ({"conditions": {"only": {}}}, "conditions"),
     ({"conditions": {"a": {}, "b": {"rules": 1}}}, "conditions.b"),
     ({"conditions": {"a": {"randomize": {}}, "b": {}}}, "conditions.a"),
     ({"conditions": {"a": {}, "b": {"randomize": {"dynamics": {"colour": {"fixed": 1}}}}}},
      "conditions.b"),
     ({"evaluation": {"seeds": 2}}, "evaluation"), ({"training_seeds": []}, "training_seeds"),
     ({"training_seeds": [0, 0]}, "training_seeds"), ({"training_seeds": [True]}, "training_seeds"),
     ({"suites": "fall_rule"}, "suites"), ({"env_seed": "50000"}, "env_seed"),
     ({"env_seed": 100}, "env_seed"), ({"timesteps": -5}, "timesteps")],
)  # fmt: skip
def test_a_bad_config_is_an_error_that_names_it(tmp_path, change, named):
    config = yaml.safe_load(generalisation.CONFIG.read_text())
    config.update(change)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(config))
    with pytest.raises(ValueError, match=named):
        generalisation.load_config(path)


@pytest.mark.parametrize(
    ("key", "value"),
    [("seeds", 0), ("max_cycles", "200"), ("mpc_k", 1.5), ("schedules", "uniform")],
)
def test_a_bad_evaluation_value_is_an_error_that_names_it(tmp_path, key, value):
    config = yaml.safe_load(generalisation.CONFIG.read_text())
    config["evaluation"][key] = value
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(config))
    with pytest.raises(ValueError, match=f"evaluation.{key}"):
        generalisation.load_config(path)


def test_training_seeds_that_reach_into_a_scored_split_are_refused():
    config = generalisation.load_config(generalisation.CONFIG)
    suites = [generalisation.suite_of(config, name) for name in config["suites"]]
    generalisation.check_training_seeds(config, suites)  # the bundled run: inside a train split
    with pytest.raises(ValueError, match="validation"):
        generalisation.check_training_seeds({**config, "training_seeds": [0, 10]}, suites)


def write_episodes(folder: Path, returns: dict[str, list[float]]) -> None:
    folder.mkdir(parents=True)
    fields = [
        f.name for f in dataclasses.fields(harness.Episode) if f.name not in harness.NOT_IN_CSV
    ]
    with open(folder / "episodes.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields)
        writer.writeheader()
        for policy, values in returns.items():
            for seed, value in enumerate(values):
                row = {"policy": policy, "seed": seed, "episode_return": value, "cycles": 4,
                       "final_abs_s": 0.0, "t_all": "", "energy": 0.0}  # fmt: skip
                writer.writerow(row)


@pytest.mark.parametrize(("randomised", "shows"), [((8, 9, 10), "helped"), ((2, 3, 4), "hurt"),
                                                   ((9, 3, 7), "no difference")])  # fmt: skip
def test_a_splits_numbers_and_what_they_show(tmp_path, randomised, shows):
    config = {"conditions": {"nominal": {}, "randomised": {"randomize": {}}},
              "training_seeds": [0, 1, 2]}  # fmt: skip
    returns = {"random": [0.0, 0.0], "mpc:clairvoyant:2:2": [10.0, 10.0], "uniform": [4.0, 4.0]}
    for s, value in enumerate((5, 6, 7)):
        returns[f"ppo:ppo_nominal_s{s}"] = [value - 0.5, value + 0.5]
    for s, value in enumerate(randomised):
        returns[f"ppo:ppo_randomised_s{s}"] = [value - 0.5, value + 0.5]
    write_episodes(tmp_path / "split", returns)
    numbers = generalisation.split_numbers(tmp_path / "split", config)
    nominal = numbers["conditions"]["nominal"]
    assert nominal["by_training_seed"] == pytest.approx([0.5, 0.6, 0.7])
    assert nominal["score"] == pytest.approx(0.6)
    mean, _ = numbers["seed_difference"]
    assert mean == pytest.approx(sum(randomised) / 30 - 0.6)
    assert generalisation.verdict(numbers["seed_difference"]).startswith(shows)
    assert numbers["best_schedule"] == (
        "uniform",
        pytest.approx(0.4),
    )  # random is not a schedule here
