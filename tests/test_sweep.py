"""`seg-env sweep` with the local backend (Optuna), and the tuned-schedules file it writes.
The Ray Tune sweep is in tests/test_ray.py."""

from __future__ import annotations

import pytest

from seg_env.agents import schedules
from seg_env.agents.schedules import available_schedules, make_schedule, tuned_schedules
from seg_env.agents.sweep import load_sweep, run_sweep
from seg_env.envs.env import VibratoryBedEnv

MIXING = "seg_env/VibratoryMixing-v1"


def config(**changes):
    data = {
        "name": "inverse_local", "env": MIXING, "schedule": "inverse",
        "params": {"wall": {"low": 0.0, "high": 5.0}, "centre": {"low": 0.0, "high": 5.0}},
        "start": {"wall": 5.0, "centre": 0.0}, "trials": 4,
        "tuning_seeds": {"first": 20_000, "count": 4},
        "rescore_seeds": {"first": 30_000, "count": 4}, "max_cycles": 10,
    }  # fmt: skip
    data.update(changes)
    return data


def test_a_local_sweep_writes_its_files_and_an_entry_evaluate_can_run(tmp_path, monkeypatch):
    monkeypatch.setenv("SEG_ENV_HOME", str(tmp_path / "home"))  # the user folder
    result, written = run_sweep(load_sweep(config()), tmp_path / "out")
    tuned = tmp_path / "home" / "tuned_schedules.yaml"
    assert written[-1] == tuned and tuned.is_file()
    assert [p.name for p in written] == ["trials.csv", "summary.md", "score.png", tuned.name]
    assert result.trials[0] == ({"wall": 5.0, "centre": 0.0}, result.trials[0][1])
    assert result.best_tuning == max(s for _, s in result.trials)
    assert len((tmp_path / "out" / "trials.csv").read_text().splitlines()) == 1 + 4
    stored = result.best if result.rescore_best[0] >= result.rescore_start[0] else {
        "wall": 5.0, "centre": 0.0}  # fmt: skip
    assert tuned_schedules()["inverse_local"]["params"] == stored
    assert "inverse_local" in available_schedules(MIXING)
    assert "inverse_local" not in available_schedules("seg_env/VibratorySeparation-v1")
    policy = make_schedule("inverse_local", VibratoryBedEnv(task="mixing"))
    assert policy.profile[0] == stored["wall"]
    # the bundled entries are still there beside the user's
    assert set(tuned_schedules(schedules.BUNDLED_TUNED)) <= set(tuned_schedules())


def test_a_sweep_resumes_from_its_optuna_storage(tmp_path):
    from seg_env.agents.sweep import search_optuna

    whole = search_optuna(load_sweep(config(trials=5)), tmp_path / "whole.db")
    part = search_optuna(load_sweep(config(trials=2)), tmp_path / "part.db")  # "stopped"
    resumed = search_optuna(load_sweep(config(trials=5)), tmp_path / "part.db")
    assert len(whole) == 5 and resumed[:2] == part
    assert resumed == whole  # the same proposals as an uninterrupted sweep
    again = search_optuna(load_sweep(config(trials=5)), tmp_path / "part.db", fresh=True)
    assert again == whole


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"trails": 3}, "trails"),
        ({"schedule": "zigzag"}, "schedule"),
        ({"env": "CartPole-v1"}, "env"),
        ({"params": {"wall": {"low": 5.0, "high": 1.0}}}, "params.wall"),
        ({"start": {"wall": 9.0, "centre": 0.0}}, "start.wall"),
        ({"tuning_seeds": {"first": 10_000, "count": 8}}, "tuning_seeds"),
        ({"rescore_seeds": {"first": 20_002, "count": 8}}, "rescore_seeds"),
        ({"params": {"lift": {"low": 0.0, "high": 5.0}}, "start": {"lift": 1.0}}, "params"),
        ({"name": "uniform"}, "name"),
        (
            {
                "params": {
                    "wall": {"low": 0.0, "high": float("inf")},
                    "centre": {"low": 0.0, "high": 5.0},
                }
            },
            "params.wall",
        ),
        ({"tuning_seeds": {"first": 20_000, "count": 10**7}}, "tuning_seeds.count"),
        (
            {
                "schedule": "pulsed",
                "params": {"on_cycles": {"low": 0, "high": 3}, "off_cycles": {"low": 0, "high": 3}},
                "start": {"on_cycles": 1, "off_cycles": 1},
            },
            "params",
        ),  # a corner divides by 0
        (
            {
                "schedule": "pulsed",
                "params": {"on_cycles": {"low": 1, "high": 3.5}},
                "start": {"on_cycles": 2},
            },
            "params.on_cycles",
        ),  # an integer parameter
    ],
)
def test_a_bad_sweep_config_names_the_field(change, field):
    with pytest.raises(ValueError, match=f"{field}: got"):
        load_sweep(config(**change))


def test_a_bad_tuned_entry_names_its_key(tmp_path):
    path = tmp_path / "tuned.yaml"
    path.write_text("x:\n  family: inverse\n  parms: {wall: 1}\n")
    with pytest.raises(ValueError, match="x.parms"):
        tuned_schedules(path)


def test_integer_parameters_are_searched_as_integers(tmp_path):
    cfg = load_sweep(config(schedule="pulsed", params={"on_cycles": {"low": 1, "high": 4}},
                            start={"on_cycles": 3}, trials=3))  # fmt: skip
    assert cfg.integers == ("on_cycles",)
    result, _ = run_sweep(cfg, tmp_path / "out", schedules_file=tmp_path / "t.yaml")
    assert all(p["on_cycles"] == int(p["on_cycles"]) for p, _ in result.trials)
    assert isinstance(tuned_schedules(tmp_path / "t.yaml")["inverse_local"]["params"]["on_cycles"],
                      int)  # fmt: skip
