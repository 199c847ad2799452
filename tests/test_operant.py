"""The CNM's equations against hand-computed values, and distribution properties."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hcnm_lab.learning.operant import (
    boltzmann_update,
    entropies,
    entropy,
    greedy_index,
    linear_update,
    metropolis_choice,
    project,
    temperature,
)
from hcnm_lab.learning.orientation import Orientation
from hcnm_lab.sensing.sensor import Readings

P_MIN, P_MAX = 0.001, 0.999


def test_boltzmann_update_by_hand():
    p = np.full(3, 1 / 3)
    q = boltzmann_update(p, 0, 0.1, 0.1, P_MIN, P_MAX)  # log P[0] += 1
    e = math.e
    assert q == pytest.approx([e / (e + 2), 1 / (e + 2), 1 / (e + 2)])


def test_boltzmann_update_clips_into_theorem_1_bounds():
    q = boltzmann_update(np.full(3, 1 / 3), 2, 1.0, 1e-6, P_MIN, P_MAX)  # delta/KT = 1e6
    assert q == pytest.approx([0.001, 0.001, 0.998])  # p_min binds: 1 - 2 * 0.001
    assert q.min() >= P_MIN - 1e-12 and q.max() <= P_MAX + 1e-12
    assert q.sum() == pytest.approx(1.0)
    q = boltzmann_update(np.full(3, 1 / 3), 2, -1.0, 1e-6, P_MIN, P_MAX)
    assert q == pytest.approx([0.4995, 0.4995, 0.001])


def test_project_fixes_entries_pushed_out_by_renormalising():
    # Clip once and renormalise: [0.999, 0.001, 0.001] / 1.001 puts 0.000999 < p_min.
    q = project(np.array([1.0, 0.0, 0.0]), P_MIN, P_MAX)
    assert q == pytest.approx([0.998, 0.001, 0.001])
    with pytest.raises(ValueError):
        project(np.full(3, 1 / 3), 0.4, 0.5)


def test_linear_update_reward_and_penalty():
    p = np.array([0.5, 0.25, 0.25])
    q = linear_update(p, 0, 0.05, 0.1, 0.05, P_MIN, P_MAX)  # d = 1
    assert q == pytest.approx([0.55, 0.225, 0.225])
    q = linear_update(p, 0, -0.025, 0.1, 0.05, P_MIN, P_MAX)  # d = -0.5
    assert q == pytest.approx([0.475, 0.2625, 0.2625])
    q = linear_update(p, 0, 10.0, 1.0, 0.05, P_MIN, P_MAX)  # d clipped to 1, P[k] -> 1
    assert q == pytest.approx([0.998, 0.001, 0.001])


def test_metropolis_high_temperature_samples_p():
    v = np.array([0.9, 0.0, -0.5])
    p = np.array([0.2, 0.3, 0.5])
    rng = np.random.default_rng(0)
    picks = [metropolis_choice(v, p, 1e4, *rng.random(2)) for _ in range(20000)]
    freq = np.bincount(picks, minlength=3) / len(picks)
    assert freq == pytest.approx(p, abs=0.015)


def test_metropolis_low_temperature_is_greedy_on_v():
    v = np.array([0.0, 0.3, 0.1])
    p = np.array([0.8, 0.1, 0.1])
    rng = np.random.default_rng(0)
    picks = {metropolis_choice(v, p, 1e-6, *rng.random(2)) for _ in range(2000)}
    assert picks == {1}
    assert metropolis_choice(v, p, 0.0, 0.0, 0.0) == 1
    # Acceptance is exactly exp((V[r] - V[g]) / KT): propose index 0 (u in [0, 0.8)).
    kt = 0.3 / math.log(2)  # exp(-0.3 / kt) = 0.5
    assert metropolis_choice(v, p, kt, 0.1, 0.49) == 0
    assert metropolis_choice(v, p, kt, 0.1, 0.51) == 1


def test_greedy_ties_go_to_larger_p_then_lower_index():
    assert greedy_index(np.array([1.0, 1.0, 0.0]), np.array([0.2, 0.5, 0.3])) == 1
    assert greedy_index(np.array([1.0, 1.0, 1.0]), np.full(3, 1 / 3)) == 0


def test_cooling_schedule():
    assert temperature(10000, 0.9, 0, 1e-6) == 10000
    assert temperature(10000, 0.9, 2, 1e-6) == pytest.approx(8100)
    assert temperature(10000, 0.9, 10_000, 1e-6) == 1e-6


def test_orientation_eq5_by_hand():
    o = Orientation(gamma=0.5, zeta=1.5, w_head=0.3, w_obs=0.3, w_danger=0.5, d_0=10.0,
                    d_m=0.9, d_s=0.1)
    r = Readings((2.0, 0.5, 2.0), (2.0, 0.3, 2.0), 5.0, math.pi / 2, math.pi)
    e_goal = 5 / 10 + 0.3 * 0.5
    assert o.error(2, r) == pytest.approx(e_goal)  # tending to target
    assert o.error(0, r) == pytest.approx(e_goal + 0.3 * (0.9 - 0.5) / 0.8)  # static
    assert o.error(1, r) == pytest.approx(e_goal + 0.3 * 0.75 + 0.5)  # dynamic, danger
    assert o.phi(0.65) == pytest.approx(abs(math.tanh(0.5 * 1.5 * 0.65)))
    # phi(t+1) includes de/dt over the behaviour's duration.
    assert o.outcome(0.65, 0.6, 0.5) == pytest.approx(math.tanh(0.5 * (-0.1 + 1.5 * 0.6)))
    # Progress lowers phi: with zeta >= speed / goal_tolerance chi stays >= 0.
    assert o.outcome(0.65, 0.6, 0.5) < o.phi(0.65)


@settings(max_examples=200, deadline=None)
@given(
    p=st.lists(st.floats(0.01, 1.0), min_size=2, max_size=12),
    k=st.integers(0, 11),
    delta=st.floats(-1.0, 1.0),
    kt=st.floats(1e-6, 1e4),
    linear=st.booleans(),
)
def test_updates_keep_a_distribution_within_bounds(p, k, delta, kt, linear):
    p = project(np.asarray(p) / sum(p), P_MIN, P_MAX)
    k = k % len(p)
    q = (linear_update(p, k, delta, 0.5, 0.05, P_MIN, P_MAX) if linear
         else boltzmann_update(p, k, delta, kt, P_MIN, P_MAX))
    assert q.sum() == pytest.approx(1.0, abs=1e-9)
    assert q.min() >= P_MIN - 1e-9 and q.max() <= P_MAX + 1e-9
    assert 0 <= entropy(q) <= math.log(len(q)) + 1e-9


# -- the compiled projection against the plain NumPy expressions it replaced ------------
def _numpy_project(p, p_min, p_max):
    """The projection as NumPy expressions (the code before it was compiled)."""
    n = len(p)
    q = np.clip(p, p_min, p_max)
    fixed = np.zeros(n, dtype=bool)
    for _ in range(n + 1):
        total = q.sum()
        if abs(total - 1.0) <= 1e-12:
            break
        free = ~fixed
        free &= (q > p_min) if total > 1.0 else (q < p_max)
        mass_fixed, mass_free = q[~free].sum(), q[free].sum()
        if mass_free <= 0:
            break
        q[free] *= (1.0 - mass_fixed) / mass_free
        over, under = q > p_max, q < p_min
        q[over], q[under] = p_max, p_min
        fixed |= over | under
    return q / q.sum()


def _numpy_metropolis(v, p, kt, u1, u2):
    g = greedy_index(v, p)
    if kt <= 0.0:
        return g
    r = min(int(np.searchsorted(np.cumsum(p), u1, side="right")), len(p) - 1)
    if r == g:
        return g
    return r if u2 < math.exp(min(0.0, (v[r] - v[g]) / kt)) else g


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore:overflow encountered")  # both sides alike
def test_compiled_updates_equal_numpy_bit_for_bit():
    """project, boltzmann_update (into a new array and in place) and metropolis_choice
    give the NumPy versions' floats exactly, for 2 to 40 options (NumPy adds 8 or more
    entries pairwise), at and off the bounds."""
    rng = np.random.default_rng(7)
    slow = 0
    for _ in range(20000):
        n = int(rng.integers(2, 41))
        p = 0.99 * rng.dirichlet(np.full(n, rng.uniform(0.01, 3.0))) + 0.01 / n  # P > 0
        p_min = float(rng.choice([0.0, 0.001, 0.01]))
        p_max = float(rng.choice([0.9, 0.999, 1.0]))
        if n * p_min > 1 or n * p_max < 1:
            continue
        assert project(p, p_min, p_max).tobytes() == _numpy_project(p, p_min, p_max).tobytes()
        k, d = int(rng.integers(n)), float(rng.normal())
        kt = float(rng.choice([1e-4, 0.05, 1.0, 1e4]))
        logp = np.log(p)
        logp[k] += d / kt
        logp -= logp.max()
        q = np.exp(logp)
        want = _numpy_project(q / q.sum(), p_min, p_max)
        slow += bool(np.any(q / q.sum() > p_max) or np.any(q / q.sum() < p_min))
        assert boltzmann_update(p, k, d, kt, p_min, p_max).tobytes() == want.tobytes()
        row = p.copy()  # in place, as HCNM updates its P rows
        assert boltzmann_update(row, k, d, kt, p_min, p_max, out=row) is row
        assert row.tobytes() == want.tobytes()
        v = rng.normal(size=n)
        v[rng.integers(n)] = v[rng.integers(n)]  # ties
        u1, u2 = rng.random(2)
        assert metropolis_choice(v, p, kt, u1, u2) == _numpy_metropolis(v, p, kt, u1, u2)
    assert slow > 1000  # the clipping loop ran, not only the in-bounds case


def test_entropies_are_each_entropy_bit_for_bit():
    """Many distributions of mixed lengths (some with zero entries, some of more than 8
    entries, where NumPy's sum goes pairwise), in an order that mixes the lengths."""
    rng = np.random.default_rng(11)
    ps = []
    for _ in range(400):
        n = int(rng.choice([2, 3, 4, 6, 7, 8, 9, 16, 20, 33]))
        p = rng.dirichlet(np.ones(n))
        if rng.random() < 0.2:
            p[int(rng.integers(n))] = 0.0  # entropy skips it; the row's group goes one by one
            p /= p.sum()
        ps.append(p)
    got = entropies(ps)
    assert got == [entropy(p) for p in ps]
    assert all(isinstance(v, float) for v in got)
    assert entropies([]) == []
