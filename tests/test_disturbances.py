"""The disturbance wrappers (seg_env.envs.disturbances): each vector form equals SyncVectorEnv
of its single form bit for bit under every autoreset mode, each has its hand-checkable effect,
their generators leave the start beds alone, seeds repeat, and bad parameters are refused."""

from __future__ import annotations

import gymnasium as gym
import numba
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode
from gymnasium.wrappers import DelayObservation
from helpers import random_actions, run_staggered, same

from seg_env import ENV_IDS
from seg_env.envs.disturbances import (
    ActionLag,
    DropColumns,
    LiftGain,
    ObservationDelay,
    ObservationNoise,
    StuckZone,
    VectorActionLag,
    VectorDropColumns,
    VectorLiftGain,
    VectorObservationDelay,
    VectorObservationNoise,
    VectorStuckZone,
)

MIXING = ENV_IDS[0]
N = 3
WIDTH = 55  # the columns of the mixing scenario's container (its surface observation is 2 W)


@pytest.fixture(autouse=True, scope="module")
def one_numba_thread():
    """One numba thread: the results do not depend on it (tests/test_vector.py), and a busy
    machine runs these small batches far faster without the threads' handshakes."""
    before = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(before)


def sync_of(single, mode, obs="features", action="continuous"):
    return gym.make_vec(MIXING, num_envs=N, vectorization_mode="sync", wrappers=[single],
                        vector_kwargs={"autoreset_mode": mode}, max_episode_steps=9, obs=obs,
                        action=action)  # fmt: skip


def native(mode=AutoresetMode.NEXT_STEP, obs="features", action="continuous", n=N, steps=9):
    return gym.make_vec(MIXING, num_envs=n, vectorization_mode="vector_entry_point",
                        autoreset_mode=mode, max_episode_steps=steps, obs=obs,
                        action=action)  # fmt: skip


ALL_MODES = list(AutoresetMode)
NEXT = [AutoresetMode.NEXT_STEP]
SURFACE_STD = np.r_[np.full(WIDTH, 0.02), np.zeros(WIDTH)]  # the heights alone

# name: (single wrapper, vector wrapper, obs, action, modes)
CASES = {
    "noise": (lambda e: ObservationNoise(e, 0.05), lambda v: VectorObservationNoise(v, 0.05),
              "features", "continuous", ALL_MODES),
    "noise-unclipped-per-component": (lambda e: ObservationNoise(e, SURFACE_STD, clip=False),
                                      lambda v: VectorObservationNoise(v, SURFACE_STD, False),
                                      "surface", "continuous", NEXT),
    "delay-reset": (lambda e: ObservationDelay(e, 2), lambda v: VectorObservationDelay(v, 2),
                    "features", "continuous", ALL_MODES),
    "delay-zeros-gymnasium": (lambda e: DelayObservation(e, 2),
                              lambda v: VectorObservationDelay(v, 2, start="zeros"),
                              "features", "continuous", ALL_MODES),
    "lag-first": (lambda e: ActionLag(e, 2), lambda v: VectorActionLag(v, 2), "features",
                  "continuous", ALL_MODES),
    "lag-low-discrete": (lambda e: ActionLag(e, 3, initial="low"),
                         lambda v: VectorActionLag(v, 3, initial="low"), "features", "discrete",
                         NEXT),
    "stuck": (lambda e: StuckZone(e, 2, 0.5), lambda v: VectorStuckZone(v, 2, 0.5), "features",
              "continuous", NEXT),
    "gain": (lambda e: LiftGain(e, [0.5, 1.0, 1.5, 2.0, 0.8]),
             lambda v: VectorLiftGain(v, [0.5, 1.0, 1.5, 2.0, 0.8]), "features", "continuous",
             NEXT),
    "drop-step": (lambda e: DropColumns(e, n=3, resample="step"),
                  lambda v: VectorDropColumns(v, n=3, resample="step"), "surface", "continuous",
                  ALL_MODES),
    "drop-episode": (lambda e: DropColumns(e, n=5), lambda v: VectorDropColumns(v, n=5),
                     "surface", "continuous", NEXT),
}  # fmt: skip
PARAMS = [pytest.param(name, mode, id=f"{name}-{mode.name}")
          for name, case in CASES.items() for mode in case[4]]  # fmt: skip


def check_equal(a, b):
    ends = [out[3] for out in a[1:] if len(out) == 5 and out[3].any()]
    assert len(ends) >= 3 and not all(e.all() for e in ends), "staggered ends in the run"
    for k, (x, y) in enumerate(zip(a, b, strict=True)):
        assert same(x, y), f"output {k} differs"


@pytest.mark.parametrize(("name", "mode"), PARAMS)
def test_vector_form_equals_sync_of_single_form(name, mode):
    single, vector, obs, action, _ = CASES[name]
    wrapped = vector(native(mode, obs, action))
    assert (
        wrapped.single_observation_space
        == sync_of(single, mode, obs, action).single_observation_space
    )
    a = run_staggered(wrapped, 26, action)
    b = run_staggered(sync_of(single, mode, obs, action), 26, action)
    if mode == AutoresetMode.SAME_STEP:
        assert any("final_obs" in out[4] for out in a[1:] if len(out) == 5)
    check_equal(a, b)


def test_vector_forms_stack_and_work_on_any_vector_env():
    """A stack (lag, delay, noise) on SyncVectorEnv of the plain env, under SAME_STEP, equals
    SyncVectorEnv of the stacked single forms."""
    mode = AutoresetMode.SAME_STEP

    def single(e):
        return ObservationNoise(ObservationDelay(ActionLag(e, 2), 1), 0.02)

    plain_sync = sync_of(lambda e: e, mode)
    stacked = VectorObservationNoise(VectorObservationDelay(VectorActionLag(plain_sync, 2), 1),
                                     0.02)  # fmt: skip
    check_equal(run_staggered(stacked, 26), run_staggered(sync_of(single, mode), 26))


# ---------------------------------------------------------------------- the effects


def stepped(env, actions, seed=5):
    out = [env.reset(seed=seed)]
    out += [env.step(a) for a in actions]
    return out


def actions_of(steps, action="continuous", seed=1):
    return list(random_actions(np.random.default_rng(seed), steps, action))


@pytest.mark.parametrize("start", ["reset", "zeros"])
def test_the_delay_shows_the_observation_k_steps_back(start):
    k, acts = 3, actions_of(8)
    plain = stepped(gym.make(MIXING), acts)
    late = stepped(ObservationDelay(gym.make(MIXING), k, start=start), acts)
    for t, out in enumerate(late):
        want = plain[max(t - k, 0)][0] if start == "reset" or t >= k else np.zeros(23, np.float32)
        assert same(out[0], want), t
        assert same(out[1:], plain[t][1:]), t  # rewards, ends and infos are not delayed
    assert not same(plain[k][0], plain[0][0])


@pytest.mark.parametrize(("initial", "action"), [("first", "continuous"), ("low", "continuous"),
                                                 ("low", "discrete"), ([0, 5, 2, 1, 3], "discrete"),
                                                 (np.full(5, 0.25), "continuous")])  # fmt: skip
def test_the_lag_applies_the_action_k_steps_back(initial, action):
    k, acts = 2, actions_of(9, action)
    if isinstance(initial, str):
        default = acts[0] if initial == "first" else np.zeros(5) - (action == "continuous")
    else:
        default = np.asarray(initial)
    shifted = [default] * k + acts[:-k]
    plain = gym.make(MIXING, action=action)
    lagged = ActionLag(gym.make(MIXING, action=action), k, initial=initial)
    assert same(stepped(lagged, acts), stepped(plain, shifted))
    assert np.array_equal(lagged.last_applied, shifted[-1])
    a, b = lagged.unwrapped.get_state(), plain.unwrapped.get_state()
    assert same(a["engine"], b["engine"]) and a["np_random"] == b["np_random"]
    # a reset restarts the queue: the first step applies the default again
    lagged.reset(seed=2)
    lagged.step(acts[3])
    want = acts[3] if isinstance(initial, str) and initial == "first" else default
    assert np.array_equal(lagged.last_applied, want)


def test_the_vector_lag_skips_the_ignored_action_of_an_autoreset():
    envs = VectorActionLag(native(n=2, steps=3), 1)
    envs.reset(seed=0)
    acts = [np.full((2, 5), v, np.float32) for v in (0.1, 0.2, 0.3, 0.4, 0.5, 0.6)]
    applied = []
    for a in acts:
        _, _, _, truncated, _ = envs.step(a)
        applied.append(envs.last_applied[0, 0])
    # episode: 0.1 0.2 0.3 (truncated), 0.4 ignored (the reset), then 0.5 applied first
    assert np.allclose(applied, [0.1, 0.1, 0.2, 0.4, 0.5, 0.5])


def test_a_stuck_zone_holds_its_value():
    acts = actions_of(6)
    held = [np.where(np.arange(5) == 1, -1.0, a) for a in acts]
    assert same(stepped(StuckZone(gym.make(MIXING), 1, -1.0), acts),
                stepped(gym.make(MIXING), held))  # fmt: skip
    other = [np.where(np.arange(5) == 1, 0.9, a) for a in acts]  # the stuck zone's input
    assert same(stepped(StuckZone(gym.make(MIXING), 1, -1.0), other),
                stepped(StuckZone(gym.make(MIXING), 1, -1.0), acts))  # fmt: skip
    discrete = StuckZone(gym.make(MIXING, action="discrete"), 4, 5)
    assert np.array_equal(discrete.action(np.array([0, 1, 2, 3, 0])), [0, 1, 2, 3, 5])


def test_the_gain_scales_the_commanded_lift():
    env = gym.make(MIXING).unwrapped

    def lift(a):
        return env.lift_from_action(np.asarray(a, np.float64))

    half, double = LiftGain(gym.make(MIXING), 0.5), LiftGain(gym.make(MIXING), 2.0)
    ones = np.ones(5, np.float32)
    # 5 rows commanded at gain 0.5 are 2.5 rows: what the action 0 commands
    assert np.array_equal(half.action(ones), np.zeros(5))
    assert same(lift(half.action(ones)), lift(np.zeros(5)))
    assert np.array_equal(double.action(-0.5 * ones), np.zeros(5))  # 1.25 rows -> 2.5
    assert np.array_equal(double.action(-ones), -ones)  # no lift stays no lift
    lifts, clipped = lift(double.action(0.5 * ones))  # 3.75 rows -> 7.5: saturates at 5
    assert clipped and np.array_equal(lifts, lift(ones)[0])
    # a step with the gain is a step of the plain env with the scaled action
    acts = actions_of(5)
    gains = np.array([0.5, 1.0, 1.5, 2.0, 0.8])
    scaled = [-1.0 + gains * (a.astype(np.float64) + 1.0) for a in acts]
    assert same(stepped(LiftGain(gym.make(MIXING), gains), acts),
                stepped(gym.make(MIXING), scaled))  # fmt: skip
    # discrete: gain * a rows, to the nearest whole row (halves up); beyond the top saturates
    discrete = LiftGain(gym.make(MIXING, action="discrete"), 0.5)
    assert np.array_equal(discrete.action(np.array([4, 5, 0, 2, 3])), [2, 3, 0, 1, 2])
    acts = actions_of(5, "discrete")
    assert same(stepped(discrete, acts),
                stepped(gym.make(MIXING, action="discrete"),
                        [np.floor(0.5 * a + 0.5) for a in acts]))  # fmt: skip
    strong = LiftGain(gym.make(MIXING, action="discrete"), 1.5)
    assert np.array_equal(strong.action(np.array([4, 5, 0, 1, 3])), [6, 8, 0, 2, 5])
    strong.reset(seed=0)
    assert strong.step(np.array([4, 5, 0, 1, 3]))[4]["action_clipped"]


def test_zero_noise_is_the_env_and_the_std_is_the_std():
    acts = actions_of(5)
    quiet = ObservationNoise(gym.make(MIXING), 0.0)
    assert same(stepped(quiet, acts), stepped(gym.make(MIXING), acts))
    noisy = ObservationNoise(gym.make(MIXING), 0.05, clip=False)
    obs, _ = noisy.reset(seed=0)
    o = noisy.unwrapped.beds.observations()[0]
    errors = np.stack([noisy.observation(o) - o for _ in range(1500)]).astype(np.float64)
    assert abs(errors.std() / 0.05 - 1) < 0.03, errors.std()
    assert abs(errors.mean()) < 0.003 and errors.min() < 0 < errors.max()
    per = ObservationNoise(gym.make(MIXING), np.r_[np.zeros(20), np.full(3, 0.1)], clip=False)
    per.reset(seed=0)
    x = per.observation(o)
    assert np.array_equal(x[:20], o[:20]) and not np.array_equal(x[20:], o[20:])
    assert noisy.observation_space.low[0] == -np.inf and per.observation_space.low[0] == 0
    clipped = ObservationNoise(gym.make(MIXING), 0.5)
    for out in stepped(clipped, acts):
        assert clipped.observation_space.contains(out[0])
        assert out[0].dtype == np.float32


def test_dropped_columns_carry_the_fill_value():
    acts = actions_of(6)
    plain = stepped(gym.make(MIXING, obs="surface"), acts)
    width = plain[0][0].size // 2
    assert width == WIDTH
    fixed = DropColumns(gym.make(MIXING, obs="surface"), columns=[0, 7], fill=-2.5)
    for out, ref in zip(stepped(fixed, acts), plain, strict=True):
        obs = out[0]
        assert np.all(obs[[0, 7, width, width + 7]] == -2.5)
        keep = np.ones(2 * width, bool)
        keep[[0, 7, width, width + 7]] = False
        assert np.array_equal(obs[keep], ref[0][keep]) and same(out[1:], ref[1:])
        assert fixed.observation_space.contains(obs)
    masks = {}
    for resample in ("episode", "step"):
        env = DropColumns(gym.make(MIXING, obs="surface", max_episode_steps=3), n=4,
                          resample=resample)  # fmt: skip
        seen = []
        outs = [env.reset(seed=5)]
        for t, ref in enumerate(plain):
            out = outs[-1] if t == 0 else env.step(acts[t - 1])
            dead = np.flatnonzero(out[0][:width] == -1.0)
            assert dead.size == 4 and np.array_equal(dead, np.flatnonzero(env.dropped))
            assert np.all(out[0][width + dead] == -1.0)
            assert np.array_equal(np.delete(out[0][:width], dead), np.delete(ref[0][:width], dead))
            seen.append(tuple(dead))
        masks[resample] = seen
    assert len(set(masks["episode"])) == 1  # one episode in 6 steps (truncated at 3, no reset)
    assert len(set(masks["step"])) > 3
    vec = VectorDropColumns(native(obs="surface", n=2), n=4)
    obs, _ = vec.reset(seed=0)
    for i in range(2):
        assert np.array_equal(
            np.flatnonzero(obs[i, :width] == -1.0), np.flatnonzero(vec.dropped[i])
        )


# ---------------------------------------------------------------------- randomness


def test_the_wrappers_generators_leave_the_start_beds_alone():
    acts = actions_of(4)
    for make, obs in ((lambda e: ObservationNoise(e, 0.1), "features"),
                      (lambda e: DropColumns(e, n=6, resample="step"), "surface")):  # fmt: skip
        plain, wrapped = gym.make(MIXING, obs=obs), make(gym.make(MIXING, obs=obs))
        ref = stepped(plain, acts, seed=11)
        out = stepped(wrapped, acts, seed=11)
        assert not same(out[0][0], ref[0][0])  # the wrapper did change what is seen
        a, b = wrapped.unwrapped.get_state(), plain.unwrapped.get_state()
        assert same(a["engine"], b["engine"]) and a["np_random"] == b["np_random"]
        assert same([o[1:] for o in out[1:]], [o[1:] for o in ref[1:]])
        plain.reset(seed=12)
        wrapped.reset(seed=12)  # the underlying start bed is the unwrapped one
        assert same(
            wrapped.unwrapped.beds.observations()[0], plain.unwrapped.beds.observations()[0]
        )
    plain, wrapped = native(n=3), VectorObservationNoise(native(n=3), 0.1)
    ref, _ = plain.reset(seed=4)
    wrapped.reset(seed=4)
    assert same(wrapped.unwrapped.beds.observations(), ref)


def test_seeds_repeat_and_a_reset_without_a_seed_continues():
    acts = actions_of(4)
    for make in (
        lambda: ObservationNoise(gym.make(MIXING), 0.05),
        lambda: DropColumns(gym.make(MIXING, obs="surface"), n=5, resample="step"),
    ):
        a, b = make(), make()
        assert same(stepped(a, acts, seed=3), stepped(b, acts, seed=3))
        assert not same(stepped(a, acts, seed=3)[0][0], stepped(b, acts, seed=4)[0][0])
        # reset(seed=None) continues the generator: the same in both, another draw than a seeded
        a.reset(seed=3)
        b.reset(seed=3)
        o = a.unwrapped.beds.observations()[0]
        a.reset(seed=9)  # the same bed for the draws below
        b.reset(seed=9)
        first = a.observation(o)
        assert same(b.observation(o), first)
        a.reset(seed=9)
        b.reset(seed=9)
        assert same(a.observation(o), first) and same(b.observation(o), first)
        a.reset()
        b.reset()
        x = a.observation(o)
        assert same(x, b.observation(o)) and not same(x, first)
    one = stepped(VectorObservationNoise(native(), 0.05), [np.zeros((N, 5))] * 3, seed=[5, 6, 7])
    two = stepped(VectorObservationNoise(native(), 0.05), [np.zeros((N, 5))] * 3, seed=5)
    assert same(one, two)


# ---------------------------------------------------------------------- parameters


@pytest.fixture(scope="module")
def envs():
    return {
        "features": gym.make(MIXING),
        "surface": gym.make(MIXING, obs="surface"),
        "image": gym.make(MIXING, obs="image"),
        "discrete": gym.make(MIXING, action="discrete"),
        "vector": native(n=2),
        "vector-surface": native(obs="surface", n=2),
        "sync": gym.make_vec(MIXING, num_envs=2, vectorization_mode="sync"),
    }


BAD = [
    ("features", lambda e: ObservationNoise(e, -0.1), r"std: got -0\.1"),
    ("features", lambda e: ObservationNoise(e, float("nan")), "std: got nan"),
    ("features", lambda e: ObservationNoise(e, np.ones(3)), r"std: .*shape \(23,\)"),
    ("features", lambda e: ObservationNoise(e, 0.1, clip="yes"), "clip: got 'yes'"),
    ("image", lambda e: ObservationNoise(e, 0.1), "observation_space: .*Box of floats"),
    ("vector", lambda e: VectorObservationNoise(e, -1.0), "std: got -1.0"),
    ("features", lambda e: ObservationDelay(e, -1), "delay: got -1, expected an integer >= 0"),
    ("features", lambda e: ObservationDelay(e, 1.5), "delay: got 1.5"),
    ("features", lambda e: ObservationDelay(e, 2, start="never"), "start: got 'never'"),
    ("vector", lambda e: VectorObservationDelay(e, -2), "delay: got -2"),
    ("features", lambda e: ActionLag(e, -1), "lag: got -1"),
    ("features", lambda e: ActionLag(e, True), "lag: got True"),
    ("features", lambda e: ActionLag(e, 1, initial="last"), "initial: got 'last'"),
    ("features", lambda e: ActionLag(e, 1, initial=np.full(5, 2.0)), "initial: .*inside"),
    ("features", lambda e: ActionLag(e, 1, initial=np.zeros(4)), r"initial: .*shape \(5,\)"),
    ("discrete", lambda e: ActionLag(e, 1, initial=np.full(5, 0.5)), "initial: got"),
    ("vector", lambda e: VectorActionLag(e, -3), "lag: got -3"),
    ("features", lambda e: StuckZone(e, 5, 0.0), r"zone: got 5, expected an integer in \[0, 4\]"),
    ("features", lambda e: StuckZone(e, -1, 0.0), "zone: got -1"),
    ("features", lambda e: StuckZone(e, 0, 1.5), r"value: got 1\.5, expected a number in \[-1,"),
    ("discrete", lambda e: StuckZone(e, 0, 2.5), r"value: got 2\.5, expected an integer in \[0,"),
    ("discrete", lambda e: StuckZone(e, 0, 6), "value: got 6"),
    ("vector", lambda e: VectorStuckZone(e, 7, 0.0), "zone: got 7"),
    ("features", lambda e: LiftGain(e, 0.0), "gain: got 0.0, expected a finite number > 0"),
    ("features", lambda e: LiftGain(e, -2), "gain: got -2"),
    ("features", lambda e: LiftGain(e, float("inf")), "gain: got inf"),
    ("features", lambda e: LiftGain(e, [1, 1, 1]), r"gain: .*sequence of 5"),
    ("features", lambda e: LiftGain(e, [1, 1, 0, 1, 1]), "gain: got"),
    ("vector", lambda e: VectorLiftGain(e, 0), "gain: got 0"),
    ("features", lambda e: DropColumns(e, n=2), "obs: got 'features', expected 'surface'"),
    ("image", lambda e: DropColumns(e, columns=[1]), "obs: got 'image'"),
    ("vector", lambda e: VectorDropColumns(e, n=2), "obs: got 'features'"),
    ("sync", lambda e: VectorDropColumns(e, n=2), "obs: got 'features'"),
    ("surface", lambda e: DropColumns(e), "columns, n: .*exactly one"),
    ("surface", lambda e: DropColumns(e, columns=[1], n=1), "columns, n: .*exactly one"),
    ("surface", lambda e: DropColumns(e, columns=[55]), r"columns: got \[55\]"),
    ("surface", lambda e: DropColumns(e, columns=[3, 3]), "columns: .*distinct"),
    ("surface", lambda e: DropColumns(e, n=56), r"n: got 56, expected an integer in \[0, 55\]"),
    ("surface", lambda e: DropColumns(e, n=-1), "n: got -1"),
    ("surface", lambda e: DropColumns(e, n=1, resample="cycle"), "resample: got 'cycle'"),
    ("surface", lambda e: DropColumns(e, n=1, fill=float("nan")), "fill: got nan"),
    ("vector-surface", lambda e: VectorDropColumns(e, n=99), "n: got 99"),
]  # fmt: skip


@pytest.mark.parametrize(("env", "make", "match"), BAD, ids=[b[2][:40] for b in BAD])
def test_bad_parameters_are_value_errors_that_name_them(envs, env, make, match):
    with pytest.raises(ValueError, match=match):
        make(envs[env])


def test_bad_actions_and_seeds_are_value_errors():
    lagged = ActionLag(gym.make(MIXING), 2)
    lagged.reset(seed=0)
    for bad in (np.zeros(4), np.full(5, np.nan), np.array(["a"] * 5)):
        with pytest.raises(ValueError, match="action: got"):
            lagged.step(bad)
    vec = VectorActionLag(native(n=2), 1)
    vec.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions: got shape \(2, 4\)"):
        vec.step(np.zeros((2, 4)))
