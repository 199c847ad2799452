"""hcnm_lab.gym.NavVectorEnv: make_vec's batched env gives what its copies' own steps
give (motion, observations, flags and infos exactly; rewards to the last bits)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import hcnm_lab.gym as hgym
from hcnm_lab.core.errors import UserError
from hcnm_lab.engine import kernels
from hcnm_lab.sensing import batch

#: A short round, so random actions end episodes (time limit) within a test's steps.
SHORT = ("sim.round_time_limit_s=15",)
#: How far a reward may be from the single env's: numba's hypot against CPython's
#: differs in the last bit of the target's distance (hcnm_lab.sensing.batch).
REWARD_TOL = 1e-12


def lockstep(vec, singles, steps, seed=3, obs_exact=True):
    """Step ``vec`` and ``singles`` (one NavEnv a copy, reset as Gymnasium's NEXT_STEP
    autoreset does) with the same random actions; check every step. Returns the
    episode ends and the largest reward difference."""
    n = vec.num_envs
    ov, _ = vec.reset(seed=seed)
    os_ = [e.reset(seed=seed + i)[0] for i, e in enumerate(singles)]
    assert np.array_equal(ov, np.array(os_))
    rng = np.random.default_rng(seed)
    pending, ends, worst = [False] * n, 0, 0.0
    for k in range(steps):
        acts = rng.integers(vec.single_action_space.n, size=n)
        ov, rv, tv, trv, iv = vec.step(acts)
        for i, env in enumerate(singles):
            if pending[i]:
                o, _ = env.reset()
                r, term, trunc, pending[i] = 0.0, False, False, False
                none = np.zeros(n, dtype=bool)  # Gymnasium's merge leaves out a key no copy gave
                assert not iv.get("_ticks", none)[i] and not iv.get("_collided", none)[i]
                assert iv["sim_time_s"][i] == 0.0
            else:
                o, r, term, trunc, info = env.step(int(acts[i]))
                pending[i] = term or trunc
                ends += pending[i]
                assert iv["_ticks"][i], (k, i)
                assert (iv["ticks"][i], iv["collided"][i]) == (info["ticks"], info["collided"])
                assert (iv["sim_time_s"][i], iv["collisions"][i]) == (info["sim_time_s"],
                                                                      info["collisions"])
                assert iv["subtask"][i] == info["subtask"], (k, i)
            if obs_exact:
                assert np.array_equal(ov[i], o), (k, i, ov[i], o)
            else:
                np.testing.assert_allclose(ov[i], o, rtol=0, atol=1e-6)
            assert (bool(tv[i]), bool(trv[i])) == (term, trunc), (k, i)
            assert abs(rv[i] - r) <= REWARD_TOL, (k, i, rv[i], r)
            worst = max(worst, abs(rv[i] - r))
        if vec.batched:  # the batched copies' poses are the single envs', bit for bit
            for i, env in enumerate(singles):
                s = env.engine.state
                assert tuple(vec._st[i, :3]) == (s.x, s.y, s.heading), (k, i)
    return ends, worst


def pair(n, scene="mixed", observation="discrete", overrides=SHORT, **vector):
    vec = gym.make_vec(hgym.ENV_ID, num_envs=n, scene=scene, observation=observation,
                       overrides=overrides, **vector)
    return vec, [hgym.NavEnv(scene, observation, overrides) for _ in range(n)]


def test_make_vec_builds_the_batched_env_and_gymnasiums_own_on_request():
    vec = gym.make_vec(hgym.ENV_ID, num_envs=3, scene="static")
    assert isinstance(vec, hgym.NavVectorEnv) and vec.batched
    assert vec.observation_space.shape == (3,) and vec.action_space.shape == (3,)
    sync = gym.make_vec(hgym.ENV_ID, num_envs=2, vectorization_mode="sync", scene="static")
    assert isinstance(sync, gym.vector.SyncVectorEnv)


@pytest.mark.parametrize("scene", ["mixed", "static", "utrap"])
def test_batched_steps_are_the_single_envs_steps(scene):
    vec, singles = pair(4, scene)
    ends, _ = lockstep(vec, singles, 600)
    assert ends >= 4  # the autoreset path ran (every copy times out at least once)


def test_batched_raw_observations_are_the_single_envs():
    vec, singles = pair(3, observation="raw")
    ends, _ = lockstep(vec, singles, 300, obs_exact=False)
    assert ends >= 3


def test_a_deferred_behaviour_is_played_by_the_copys_own_engine(monkeypatch):
    """The kernel hands a tick it is unsure of to Python (once in 10^8 ticks): make every
    copy 1's behaviour defer, as the kernel would (its state put back), and the step
    still gives the single env's."""
    real = batch.play_many
    calls = []

    def deferring(skip, actions, cmds, st, t, rows, decision, codes, *rest):
        before, t1, d1 = st[1].copy(), t[1], decision[1]
        n = real(skip, actions, cmds, st, t, rows, decision, codes, *rest)
        if n >= 0 and not skip[1] and codes[1] != kernels.DEFER:
            calls.append(1)
            st[1], codes[1], t[1], decision[1] = before, kernels.DEFER, t1, d1
            n += 1
        return n

    monkeypatch.setattr(batch, "play_many", deferring)
    vec, singles = pair(3)
    lockstep(vec, singles, 200)
    assert len(calls) > 150


@pytest.mark.parametrize("unbatched", [{"overrides": (*SHORT, "sim.engine=ticks")},
                                       {"batched": False}], ids=["ticks", "batched=False"])
def test_unbatched_scenes_step_copy_by_copy_with_the_same_results(unbatched):
    vec, singles = pair(2, **unbatched)
    assert not vec.batched
    ends, worst = lockstep(vec, singles, 300)
    assert ends >= 2 and worst == 0.0


def test_bad_actions_and_sizes_are_one_line_errors():
    vec = gym.make_vec(hgym.ENV_ID, num_envs=2, scene="static")
    vec.reset(seed=0)
    n = vec.single_action_space.n
    for bad in ([0, n], [-1, 0], [0, 0, 0]):
        with pytest.raises(ValueError, match=r"^NavVectorEnv.step: actions must be 2 ints") as e:
            vec.step(np.array(bad))
        assert "\n" not in str(e.value)
    with pytest.raises(ValueError, match="3 seeds for 2 envs"):
        vec.reset(seed=[1, 2, 3])
    with pytest.raises(UserError, match="num_envs: must be at least 1; got 0"):
        hgym.NavVectorEnv(num_envs=0, scene="static")
