"""The task written once (seg_env.envs.task, seg_env.envs.beds): parameters, the fast measures
against seg_env.metrics, the lift pipeline, the rewards' ranking, and the vector env's fork."""

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

from seg_env import ENV_IDS, metrics
from seg_env.engine.measures import measure_bed
from seg_env.engine.rng import fork_streams
from seg_env.envs.beds import BedBatch, starting_state
from seg_env.envs.env import VibratoryBedEnv
from seg_env.envs.task import MEAN_Z, N_UP, S_INDEX, TASKS, task_params
from seg_env.envs.vector import VibratoryBedVectorEnv
from seg_env.lab.seeds import first_test_seeds
from seg_env.scenario import load_scenario

MIXING, SEPARATION = ENV_IDS


# ---------------------------------------------------------------------- parameters


def test_each_task_has_its_defaults_and_overrides_replace_them():
    mixing, separation = task_params("mixing"), task_params("separation")
    assert (mixing.scenario, mixing.min_mean_lift, mixing.ends_at_t_all) == (
        "mixing_medium",
        1.0,
        False,
    )
    assert (separation.scenario, separation.time_cost, separation.ends_at_t_all) == (
        "fig14_medium",
        1.0,
        True,
    )
    assert task_params("separation", energy_cost=0.2, n_zones=None).energy_cost == 0.2
    assert task_params("separation", n_zones=None).n_zones == TASKS["separation"].n_zones
    env = VibratoryBedEnv(task="separation", horizon=50)
    assert env.params == task_params("separation", horizon=50)
    assert gym.spec(SEPARATION).max_episode_steps == TASKS["separation"].horizon


@pytest.mark.parametrize(
    "overrides, field",
    [
        ({"energy_cost": -1.0}, "energy_cost"),
        ({"energy_cost": float("nan")}, "energy_cost"),
        ({"time_cost": "1"}, "time_cost"),
        ({"horizon": 0}, "horizon"),
        ({"n_bands": 2.5}, "n_bands"),
        ({"min_mean_lift": 6.0}, "min_mean_lift"),
        ({"colour": 1}, "colour"),
    ],
)
def test_bad_task_parameters_are_value_errors_that_name_them(overrides, field):
    with pytest.raises(ValueError, match=field):
        task_params("mixing", **overrides)


def test_the_layout_checks_the_container():
    with pytest.raises(ValueError, match="n_zones"):
        VibratoryBedEnv(n_zones=56)
    with pytest.raises(ValueError, match="max_lift.*headroom"):
        VibratoryBedEnv(max_lift=11)


# ---------------------------------------------------------------------- fast path vs metrics


def test_batched_measures_match_the_numpy_metrics():
    """The env's numba measures (seg_env.engine.measures, seg_env.envs.task.evaluate) against
    seg_env.metrics, on beds tapped under random actions."""
    scenario = load_scenario("mixing_medium")
    beds = BedBatch(scenario, task_params("mixing"), 3, "features", "continuous")
    for i, seed in enumerate(first_test_seeds(3)):
        beds.load(i, starting_state(scenario, seed))
    rng = np.random.default_rng(0)
    for _ in range(12):
        beds.step(rng.uniform(-1, 1, (3, 5)))
    for i in range(3):
        snap = beds.snapshot(i)
        assert np.array_equal(beds.m.surface[i], metrics.surface_height(snap))
        assert np.array_equal(beds.m.top_owner[i], metrics.surface_owner(snap))
        assert beds.summary[i, S_INDEX] == pytest.approx(metrics.segregation_index(snap))
        up = metrics.intruders_at_surface(snap)
        assert np.array_equal(beds.at_top[i], up) and beds.summary[i, N_UP] == up.sum()
        z = metrics.centre_heights(snap)[metrics.intruder_ids(snap)]
        assert beds.summary[i, MEAN_Z] == pytest.approx(z.mean() / beds.layout.rows)
        assert beds.m.lacey[i] == pytest.approx(metrics.lacey_index(snap, beds.bin_size))


@pytest.mark.parametrize(("n_bands", "bin_size"), [(1, 1), (3, 2), (4, 12), (7, 5)])
def test_band_and_bin_counts_match_their_formulas(n_bands, bin_size):
    """measure_bed keeps band and bin indices as running counters; here they are computed
    from their formulas, cell by cell: band ``min(r * n_bands // depth, n_bands - 1)`` of
    the column's depth below its surface, bin ``(r // bin_size, c // bin_size)``."""
    scenario = load_scenario("mixing_medium")
    beds = BedBatch(scenario, task_params("mixing"), 1, "features", "continuous")
    beds.load(0, starting_state(scenario, first_test_seeds(1)[0]))
    beds.step(np.zeros((1, 5)))
    owner, centre = beds.state["owner"][0], beds.state["centre"][0]
    lay, n_zones = beds.layout, beds.params.n_zones
    width = owner.shape[1] - 2
    surface = np.zeros(width, np.int64)
    top, cells = np.zeros_like(surface), np.zeros_like(surface)
    band = np.zeros((2, n_zones * n_bands), np.int64)
    bins = np.zeros((3, 4000), np.int64)
    n_bins, _ = measure_bed(owner, centre, lay.species, lay.zone_of_column, n_zones, n_bands,
                            bin_size, surface, top, band[0], band[1], bins[0], bins[1], bins[2],
                            cells)  # fmt: skip
    nb_cols = -(-width // bin_size)
    assert n_bins == nb_cols * -(-surface.max() // bin_size)
    want_band, want_bins = np.zeros_like(band), np.zeros_like(bins)
    for c in range(width):
        for r in range(surface[c]):
            q = owner[r + 1, c + 1]
            if q < 0:
                continue
            big = int(not lay.small[q])
            k = lay.zone_of_column[c] * n_bands + min(r * n_bands // surface[c], n_bands - 1)
            b = (r // bin_size) * nb_cols + c // bin_size
            want_band[:, k] += (1, big)
            want_bins[:2, b] += (1, big)
    for r, c in centre - 1:
        if 0 <= r < n_bins // nb_cols * bin_size and 0 <= c < width:
            want_bins[2, (r // bin_size) * nb_cols + c // bin_size] += 1
    assert np.array_equal(band, want_band)
    assert np.array_equal(bins[:, :n_bins], want_bins[:, :n_bins])
    assert band[1].sum() > 0  # the bed has intruders under its surface


@pytest.mark.parametrize("action", ["continuous", "discrete"])
def test_the_lift_kernel_follows_the_documented_numpy_pipeline(action):
    env = VibratoryBedEnv(task="mixing", action=action)
    p, lay = env.params, env.beds.layout
    rng = np.random.default_rng(1)
    for _ in range(200):
        if action == "continuous":
            a = rng.uniform(-1.3, 1.3, 5)
            commanded = (np.clip(a, -1, 1) + 1) / 2 * p.max_lift
            clipped = bool(np.any(np.clip(a, -1, 1) != a))
        else:
            a = rng.integers(-1, p.max_lift + 2, 5).astype(float)
            commanded = np.clip(np.floor(a), 0, p.max_lift)
            clipped = bool(np.any(commanded != a))
        columns = np.arange(lay.width, dtype=float)
        profile = np.interp(columns, lay.zone_centres, commanded) * lay.attenuation
        profile = profile + max(p.min_mean_lift - profile.mean(), 0.0)
        expected = np.floor(np.clip(profile, 0, p.max_lift) + 0.5).astype(np.int64)
        lift, was_clipped = env.lift_from_action(a)
        assert np.array_equal(lift, expected) and was_clipped == clipped


# ---------------------------------------------------------------------- rewards


def separation_episodes(seeds, policies):
    """Every (policy, seed) episode of VibratorySeparation-v1 in one native vector env:
    return, total E, T_all (None if truncated), per episode."""
    n = len(seeds) * len(policies)
    venv = VibratoryBedVectorEnv(num_envs=n, task="separation", action="discrete")
    venv.reset(seed=[s for _ in policies for s in seeds])
    p = venv.params
    ret, energy = np.zeros(n), np.zeros(n)
    t_all = [None] * n
    live = np.ones(n, bool)
    for t in range(p.horizon):
        actions = np.stack([policy(t) for policy in policies for _ in seeds])
        _, rewards, terminated, truncated, info = venv.step(actions)
        ret += np.where(live, rewards, 0.0)
        energy += np.where(live, info["mean_lift"] / p.max_lift, 0.0)
        for i in np.flatnonzero(live & terminated):
            t_all[i] = t + 1
        live &= ~(terminated | truncated)
        if not live.any():
            break
    venv.close()
    return ret, energy, t_all


def constant(h):
    return lambda t: np.full(5, h)


def two_level(first, then, switch):
    return lambda t: np.full(5, first if t < switch else then)


def shaped(centre, walls):
    return lambda t: np.array([walls, centre, centre, centre, walls])


@pytest.fixture(scope="module")
def separation_runs():
    policies = [constant(h) for h in range(6)]
    policies += [two_level(a, b, 10) for a, b in ((1, 4), (4, 1), (2, 5), (5, 2), (0, 3))]
    policies += [shaped(c, w) for c, w in ((5, 1), (3, 0), (1, 5))]
    seeds = first_test_seeds(4)
    ret, energy, t_all = separation_episodes(seeds, policies)
    return ret, energy, t_all, len(seeds)


def test_finishing_beats_being_truncated_with_about_as_much_energy(separation_runs):
    ret, energy, t_all, _ = separation_runs
    pairs = 0
    for a in range(len(ret)):
        for b in range(len(ret)):
            if t_all[a] is not None and t_all[b] is None and energy[b] >= 0.8 * energy[a]:
                pairs += 1
                assert ret[a] > ret[b], (a, b, ret[a], ret[b], energy[a], energy[b])
    assert pairs >= 20, f"only {pairs} pairs: the policies must give both kinds of episode"


def test_sooner_beats_later_at_about_the_same_energy(separation_runs):
    ret, energy, t_all, _ = separation_runs
    pairs = 0
    for a in range(len(ret)):
        for b in range(len(ret)):
            if t_all[a] is None or t_all[b] is None or t_all[a] >= t_all[b]:
                continue
            if abs(energy[a] - energy[b]) <= 0.2 * max(energy[a], energy[b]):
                pairs += 1
                assert ret[a] > ret[b], (a, b, t_all[a], t_all[b], ret[a], ret[b])
    assert pairs >= 20, f"only {pairs} pairs"


def test_the_lowest_lift_is_never_the_best_constant_policy(separation_runs):
    ret, _, _, n_seeds = separation_runs
    constants = ret[: 6 * n_seeds].reshape(6, n_seeds)  # constant h = 0..5, per seed
    assert np.all(constants.argmax(axis=0) != 0)
    assert np.all(constants[0] < constants[1:].max(axis=0))


def test_the_mixing_reward_is_minus_abs_s_minus_energy():
    env = gym.make(MIXING).unwrapped
    env.reset(seed=first_test_seeds(1)[0])
    p = env.params
    for _ in range(5):
        _, reward, _, _, info = env.step(env.action_space.sample())
        s = metrics.segregation_index(env.snapshot())
        assert info["rewards"]["segregation"] == pytest.approx(-abs(s))
        assert info["rewards"]["energy"] == pytest.approx(-p.energy_cost * info["mean_lift"]
                                                          / p.max_lift)  # fmt: skip
        assert reward == pytest.approx(-abs(s) - p.energy_cost * info["mean_lift"] / p.max_lift)
        assert np.isfinite(info["lacey_index"])


# ---------------------------------------------------------------------- the fork


def steps(env, actions):
    """obs, reward, terminated, truncated, info of each action on a single env (resetting at
    an episode end, as the vector env's next step does)."""
    out, done = [], False
    for a in actions:
        if done:
            obs, info = env.reset()
            out.append((obs, 0.0, False, False, info))
            done = False
            continue
        obs, reward, terminated, truncated, info = env.step(a)
        out.append((obs, reward, terminated, truncated, info))
        done = terminated or truncated
    return out


@pytest.mark.parametrize("keep_stream", [True, False])
def test_fork_equals_set_state_on_single_envs(keep_stream):
    source = gym.make(SEPARATION, max_episode_steps=12)
    source.reset(seed=first_test_seeds(1)[0])
    for _ in range(4):
        source.step(np.full(5, 0.2, np.float32))
    state = source.unwrapped.get_state()
    venv = VibratoryBedVectorEnv(num_envs=5, max_episode_steps=12, task="separation")
    venv.reset(seed=7)
    rows = [1, 3, 4]
    obs = venv.fork(state, rows, keep_stream=keep_stream)
    derived = fork_streams(int(state["engine"]["rng"][0]), np.array(rows))
    actions = np.random.default_rng(2).uniform(-1, 1, (20, 5, 5)).astype(np.float32)
    got = [venv.step(a) for a in actions]
    ends = 0
    for k, i in enumerate(rows):
        twin = gym.make(SEPARATION, max_episode_steps=12)
        twin.reset(seed=99)
        mine = dict(state, engine=dict(state["engine"]))
        if not keep_stream:
            mine["engine"]["rng"] = np.array([derived[k]], np.uint64)
            mine["np_random"] = np.random.default_rng(int(derived[k])).bit_generator.state
        twin.reset(options={"state": mine})  # the TimeLimit count starts at 0, as the fork's
        assert np.array_equal(obs[k], twin.unwrapped.beds.observations()[0])
        for step, (x, y) in enumerate(zip(got, steps(twin, actions[:, i]), strict=True)):
            assert np.array_equal(x[0][i], y[0]), (i, step)
            assert x[1][i] == y[1] and x[2][i] == y[2] and x[3][i] == y[3], (i, step)
            assert x[4]["cycle"][i] == y[4]["cycle"], (i, step)
            assert x[4]["rewards"]["progress"][i] == y[4]["rewards"]["progress"]
            ends += bool(y[2] or y[3])
    assert ends >= 3, "the runs must cross an episode end"
    venv.fork(state, rows, keep_stream=keep_stream)  # the same actions for all three
    for _ in range(3):
        venv.step(np.tile(actions[0, 0], (5, 1)))
    clones = np.array_equal(venv.beds.state["owner"][1], venv.beds.state["owner"][3])
    assert clones == keep_stream  # exact clones stay identical, fresh streams part


def test_fork_rejects_bad_indices_and_foreign_states():
    venv = VibratoryBedVectorEnv(num_envs=2, task="separation")
    venv.reset(seed=0)
    state = venv.get_state(0)
    with pytest.raises(ValueError, match="indices"):
        venv.fork(state, [2])
    with pytest.raises(ValueError, match="indices"):
        venv.fork(state, [0, 0])
    other = VibratoryBedVectorEnv(num_envs=1, task="mixing")
    other.reset(seed=0)
    with pytest.raises(ValueError, match="scenario"):
        venv.fork(other.get_state(0), [0])


# ---------------------------------------------------------------------- imports


def test_the_vector_env_does_not_import_stable_baselines3():
    code = (
        "import sys, gymnasium as gym, seg_env, seg_env.envs.vector; "
        "e = gym.make_vec('seg_env/VibratoryMixing-v1', num_envs=2, "
        "vectorization_mode='vector_entry_point'); e.reset(seed=0); "
        "print('stable_baselines3' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300)  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "False"
