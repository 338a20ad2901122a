"""``seg-env dataset``: Minari datasets of the harness's episodes, replayed bit for bit in the
env they recover; the reference scores; the id scheme; the errors (exit code 2, one line,
nothing left behind)."""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path

import numpy as np
import pytest

from seg_env.agents import dataset as ds
from seg_env.agents import harness
from seg_env.cli import main

minari = pytest.importorskip("minari")

SEEDS = 3
CYCLES = 10
#: the cheap policies of these tests, and the reference mpc the cheap settings give
RANDOM = ["random", "--mpc-k", "2", "--mpc-h", "2"]
ORACLE = ["mpc:clairvoyant:2:2"]
IDS = {"random": "seg_env/mixing/random-v0",
       "mpc:clairvoyant:2:2": "seg_env/mixing/mpc-clairvoyant-k2-h2-v0"}  # fmt: skip


def seg_env(*args: str) -> tuple[int, str, str]:
    """``seg-env ARGS`` in this process: exit code, stdout, stderr."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(list(args))
        except SystemExit as stop:  # argparse's usage errors
            code = stop.code
    return code, out.getvalue(), err.getvalue()


def write(root: Path, policy: list[str], *more: str) -> tuple[int, str, str]:
    return seg_env("dataset", *policy, "--seeds", str(SEEDS), "--max-cycles", str(CYCLES),
                   "--out", str(root), *more)  # fmt: skip


@pytest.fixture(scope="module")
def root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A datasets root holding the random and the clairvoyant mpc datasets (the runs' cache in
    a folder of its own, never the repo's runs/)."""
    work = tmp_path_factory.mktemp("dataset")
    with pytest.MonkeyPatch.context() as patch:
        patch.chdir(work)
        for policy in (RANDOM, ORACLE):
            code, out, err = write(work / "minari", policy)
            assert code == 0, err
            assert IDS[policy[0]] in out and "episodes" in out and "ref_min_score" in out
    return work / "minari"


def load(root: Path, dataset_id: str, patch: pytest.MonkeyPatch):
    patch.setenv(ds.ROOT_VARIABLE, str(root))
    return minari.load_dataset(dataset_id)


def flat_steps(infos: list[dict]) -> dict[str, np.ndarray]:
    steps = [ds.flat_info(info) for info in infos]
    return {k: np.array([s[k] for s in steps]) for k in steps[0]}


def assert_replays(data, eval_env: bool = False) -> None:
    """Every episode of ``data``, its actions replayed in the env it recovers reset with its
    seed, gives its observations, rewards, ends and infos bit for bit."""
    metadata = list(data.storage.get_episode_metadata(data.episode_indices))
    env = data.recover_environment(eval_env=eval_env)
    for meta, episode in zip(metadata, data.iterate_episodes(), strict=True):
        obs, info = env.reset(seed=meta["seed"])
        observations, rewards, ends, infos = [obs], [], [], [info]
        for action in episode.actions:
            obs, reward, terminated, truncated, info = env.step(action)
            observations.append(obs)
            rewards.append(reward)
            ends.append((terminated, truncated))
            infos.append(info)
        assert np.array_equal(episode.observations, np.array(observations))
        assert np.array_equal(episode.rewards, np.array(rewards))
        assert np.array_equal(np.stack([episode.terminations, episode.truncations], 1),
                              np.array(ends))  # fmt: skip
        assert meta["total_steps"] == len(episode.rewards)
        expected = flat_steps(infos)
        assert set(episode.infos) == set(expected)
        assert {"segregation_index", "rewards/energy"} <= set(expected)
        for key, values in expected.items():
            assert np.array_equal(episode.infos[key], values), key
        assert set(ds.nested_infos(episode.infos)["rewards"]) == set(info["rewards"])
    env.close()


@pytest.mark.parametrize("policy", list(IDS))
def test_a_dataset_replays_bit_for_bit_in_the_env_it_recovers(root, policy, monkeypatch):
    data = load(root, IDS[policy], monkeypatch)
    assert data.total_episodes == SEEDS and data.total_steps == SEEDS * CYCLES
    metadata = list(data.storage.get_episode_metadata(data.episode_indices))
    assert [m["seed"] for m in metadata] == harness.evaluation_seeds(SEEDS)
    for episode in data.iterate_episodes():
        assert episode.truncations[-1] and not episode.terminations.any()
        assert "rewards/segregation" in episode.infos
    for eval_env in (False, True):
        env = data.recover_environment(eval_env=eval_env)
        assert env.spec.max_episode_steps == CYCLES and env.spec.kwargs == {"task": "mixing"}
        env.close()
        assert_replays(data, eval_env)


def test_episodes_that_end_early_replay_too(tmp_path, monkeypatch):
    """Separation: every intruder up ends an episode, each at its own cycle."""
    monkeypatch.chdir(tmp_path)
    root = tmp_path / "minari"
    code, out, err = seg_env("dataset", "uniform", "--env", "seg_env/VibratorySeparation-v1",
                             "--seed-list", "7,3", "--out", str(root), "--mpc-k", "2",
                             "--mpc-h", "2")  # fmt: skip
    assert code == 0, err
    data = load(root, "seg_env/separation/uniform-v0", monkeypatch)
    metadata = list(data.storage.get_episode_metadata(data.episode_indices))
    assert [m["seed"] for m in metadata] == [7, 3]
    lengths = [len(e.rewards) for e in data.iterate_episodes()]
    assert all(e.terminations[-1] for e in data.iterate_episodes()) and max(lengths) < 200
    assert data.total_steps == sum(lengths)
    assert data.recover_environment().spec.max_episode_steps == 200
    assert_replays(data)


def test_the_reference_scores_are_random_and_the_clairvoyant_mpc(root, monkeypatch):
    low = load(root, IDS["random"], monkeypatch)
    top = load(root, IDS["mpc:clairvoyant:2:2"], monkeypatch)
    for data in (low, top):
        meta = data.storage.metadata
        assert meta["ref_min_score"] < meta["ref_max_score"]
        assert meta["seg_env"]["reference_max"] == "mpc:clairvoyant:K2:H2"
        assert meta["requirements"] == [f"seg_env=={ds.__version__}"]
        assert meta["author"] == {ds.AUTHOR} and meta["description"]
        assert json.loads(meta["eval_env_spec"]) == json.loads(meta["env_spec"])
    assert low.storage.metadata["algorithm_name"] == "random"
    assert top.storage.metadata["algorithm_name"] == "mpc:clairvoyant:K2:H2"
    # the references run again unrecorded (the benchmark's tasks) give the recorded returns
    for key in ("ref_min_score", "ref_max_score"):
        assert low.storage.metadata[key] == top.storage.metadata[key], key
    for data, score in ((low, 0.0), (top, 1.0)):
        returns = np.array([e.rewards.sum() for e in data.iterate_episodes()])
        assert minari.get_normalized_score(data, returns.mean()) == pytest.approx(score, abs=1e-9)


def test_the_dataset_id_names_the_task_and_the_policy():
    assert ds.dataset_id("seg_env/VibratoryMixing-v1", "random") == "seg_env/mixing/random-v0"
    assert ds.dataset_id("seg_env/VibratorySeparation-v1", "mpc:fresh:K32:H10") == (
        "seg_env/separation/mpc-fresh-k32-h10-v0"
    )
    assert ds.dataset_name("inverse_tuned") == "inverse-tuned"
    assert ds.dataset_name("ppo:ppo-mixing-s0") == "ppo-mixing-s0"
    assert ds.dataset_name("ppo:ppo_VibratoryMixing-v1_s0") == "ppo-vibratorymixing-v1-s0"
    assert ds.dataset_name("ppo:best") == "ppo-best"
    for name in ("random", "mpc:clairvoyant:K2:H2", "ppo:ppo_VibratoryMixing-v1_s0"):
        assert minari.dataset.minari_dataset.parse_dataset_id(
            ds.dataset_id("seg_env/VibratoryMixing-v1", name)) == (
            "seg_env/mixing", ds.dataset_name(name), 0)  # fmt: skip


def test_nested_infos_undo_the_flattening():
    info = {"cycle": 3, "_cycle": True, "rewards": {"energy": -0.5, "_energy": True}}
    flat = ds.flat_infos([info, info])
    assert flat == {"cycle": [3, 3], "rewards/energy": [-0.5, -0.5]}
    assert ds.nested_infos(flat) == {"cycle": [3, 3], "rewards": {"energy": [-0.5, -0.5]}}


def leftovers(folder: Path) -> list[str]:
    """Every file and folder under ``folder`` (none when it is not there)."""
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*")) if folder.exists() else []


@pytest.mark.parametrize(
    "args, problem",
    [
        (["no-such-policy"], "policy"),
        (["mpc:clairvoyant:0:2"], "mpc k"),
        (["random", "--seeds", "0"], "--seeds"),
        (["random", "--seeds", "two"], "--seeds"),
        (["random", "--seed-list", "9-3"], "--seed-list"),
        (["random", "--env", "seg_env/Nope-v1"], "env"),
    ],
)
def test_a_bad_argument_is_one_line_exit_2_and_writes_nothing(tmp_path, monkeypatch, args,
                                                              problem):  # fmt: skip
    monkeypatch.chdir(tmp_path)
    out = tmp_path / "minari"
    code, stdout, err = seg_env("dataset", *args, "--max-cycles", "2", "--out", str(out))
    assert code == 2 and stdout == ""
    last = err.strip().splitlines()[-1]
    assert last.startswith("seg-env") and "error" in last and problem in last, err
    if "--seeds" not in args:  # argparse's own errors print the usage first
        assert len(err.strip().splitlines()) == 1, err
    assert leftovers(tmp_path) == [], "nothing may be written, not even the runs' cache"


def test_an_unwritable_out_is_one_line_exit_2_and_runs_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "a_file").write_text("not a folder")
    code, stdout, err = write(tmp_path / "a_file" / "minari", RANDOM)
    assert code == 2 and stdout == ""
    assert len(err.strip().splitlines()) == 1 and "--out" in err and "a_file" in err, err
    assert leftovers(tmp_path) == ["a_file"]


def test_an_existing_dataset_is_refused_unless_forced(root, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the runs' cache: a fresh one
    before = {p: p.stat().st_mtime_ns for p in (root / IDS["random"]).rglob("*")}
    code, stdout, err = write(root, RANDOM)
    assert code == 2 and stdout == "" and len(err.strip().splitlines()) == 1, err
    assert IDS["random"] in err and "already exists" in err and "--force" in err
    assert {p: p.stat().st_mtime_ns for p in (root / IDS["random"]).rglob("*")} == before
    assert leftovers(tmp_path) == [], "refused before any episode ran"
    from seg_env import cache

    for computed in ("some", "none: every run is in the cache"):
        before = cache.COMPUTED[0]
        code, stdout, err = write(root, RANDOM, "--force")
        assert code == 0, err
        assert (cache.COMPUTED[0] > before) == (computed == "some"), computed
    assert not [p for p in root.iterdir() if p.name.startswith(ds.TEMPORARY)]
    data = load(root, IDS["random"], monkeypatch)
    assert data.total_episodes == SEEDS
    assert_replays(data)


def test_a_run_stopped_half_way_leaves_no_folder_behind(tmp_path, monkeypatch):
    from seg_env import cache

    monkeypatch.chdir(tmp_path)
    # the recorded run's one task is computed, then the first reference run stops
    monkeypatch.setenv(cache.STOP_AFTER, str(cache.COMPUTED[0] + 1))
    with pytest.raises(cache.StoppedForTestError):
        write(tmp_path / "new" / "minari", RANDOM)
    assert not (tmp_path / "new").exists(), leftovers(tmp_path / "new")
    assert (tmp_path / "runs" / "cache").is_dir(), "the finished task is kept for a rerun"
