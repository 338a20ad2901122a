"""Generalisation suites: their files, their seed sets, `benchmark --suite` and `train --suite`."""

import subprocess
import sys

import pytest
import yaml

from seg_env.agents.suites import SUITE_SEED_BASE, available_suites, load_suite, parse_suite

HARNESS_RANGES = (range(0, 10_000), range(10_000, 20_000), range(20_000, 30_000))


def seg_env(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "seg_env.cli", *args], capture_output=True,
                          text=True, timeout=900, cwd=cwd)  # fmt: skip


def test_the_bundled_suites_and_their_disjoint_seed_sets():
    names = available_suites()
    assert {"in_distribution", "fall_rule", "material", "disturbed"} <= set(names)
    everything = []
    for name in names:
        suite = load_suite(name)
        assert suite.train and suite.validation and suite.tests
        for split in suite.splits:
            assert split.seeds.start >= SUITE_SEED_BASE
            assert split.seeds.start >= max(r.stop for r in HARNESS_RANGES)
            everything.append((name, split.name, split.seeds))
    for i, (a_suite, a, ra) in enumerate(everything):
        for b_suite, b, rb in everything[i + 1 :]:
            assert ra.stop <= rb.start or rb.stop <= ra.start, (a_suite, a, b_suite, b)
    fall = load_suite("fall_rule")
    assert [t.randomize["dynamics"]["fall"]["fixed"] for t in fall.tests] == [
        "unzip", "synchronous_drop"]  # fmt: skip
    assert load_suite("material").tests[1].scenario == "mixing_large"
    assert load_suite("disturbed").tests[1].disturbances


GOOD = {"task": "mixing", "train": {"seeds": [30000, 30009]},
        "validation": {"seeds": [30010, 30019]},
        "test": {"t": {"seeds": [30020, 30029]}}}  # fmt: skip


@pytest.mark.parametrize(
    ("change", "named"),
    [
        ({"colour": "red"}, "colour"),
        ({"train": {"seeds": [30000, 30009], "rules": {}}}, "rules"),
        ({"validation": {"seeds": [30005, 30019]}}, "overlap"),
        ({"train": {"seeds": [9000, 9009]}}, "seeds"),
        ({"test": {"t": {"seeds": [30020, 30029],
                         "randomize": {"dynamics": {"fall": {"fixed": "x"}}}}}}, "fall"),
        ({"test": {"t": {"seeds": [30020, 30029], "disturbances": [{"kind": "wind"}]}}},
         "disturbances"),
        ({"test": {"t": {"seeds": [30020, 30029],
                         "disturbances": [{"kind": "action_lag", "lag": -1}]}}}, "lag"),
        ({"test": {}}, "test"),
        ({"task": "sorting"}, "task"),
    ],
)  # fmt: skip
def test_a_bad_suite_is_a_value_error_that_names_it(change, named):
    with pytest.raises(ValueError, match=named):
        parse_suite({**GOOD, **change}, "bad")


def test_a_bad_suite_file_is_one_line_exit_2(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump({**GOOD, "validation": {"seeds": [30000, 30019]}}))
    result = seg_env("benchmark", "--suite", str(path), "--seeds", "1")
    assert result.returncode == 2 and "overlap" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and "Traceback" not in result.stderr
    result = seg_env("benchmark", "--suite", "no_such_suite")
    assert result.returncode == 2 and "fall_rule" in result.stderr


def test_benchmark_suite_scores_each_split_from_random_to_the_oracle(tmp_path):
    out = tmp_path / "suite"
    result = seg_env("benchmark", "--suite", "fall_rule", "--seeds", "2", "--max-cycles", "6",
                     "--policies", "random", "uniform", "mpc:clairvoyant:2:2",
                     "mpc:fresh:2:2", "--out", str(out))  # fmt: skip
    assert result.returncode == 0, result.stderr[-2000:]
    text = (out / "suite.md").read_text()
    rows = {line.split(" | ")[0].lstrip("| "): line for line in text.splitlines()
            if line.startswith("| ") and "---" not in line}  # fmt: skip
    assert "gap: unzip" in rows["policy"] and "gap: synchronous_drop" in rows["policy"]
    assert (
        rows["random"].count("0.00 ±") == 4 and rows["mpc:clairvoyant:K2:H2"].count("1.00 ±") == 4
    )
    for split in ("train", "validation", "unzip", "synchronous_drop"):
        assert (out / split / "episodes.csv").exists() and (out / split / "summary.md").exists()
    seeds = (out / "unzip" / "summary.md").read_text()
    assert "61000..61001" in seeds


def test_train_suite_trains_on_the_train_split(tmp_path):
    out = tmp_path / "run"
    result = seg_env("train", "--suite", "in_distribution", "--timesteps", "64", "--out",
                     str(out))  # fmt: skip
    assert result.returncode == 0, result.stderr[-2000:]
    config = yaml.safe_load((out / "config.yml").read_text())
    assert config["env_seed"] == 30000
    assert config["env_kwargs"]["randomize"] == load_suite("in_distribution").train.randomize
    assert seg_env("train", "--suite", "in_distribution", "--seed", "10").returncode == 2
