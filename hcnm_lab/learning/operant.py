"""The CNM's equations as pure functions (Eqs. 4, 7-8, 10-12; SPEC section 4).

Small arrays (3 to 20 entries) are updated one decision at a time, so these work on
Python floats and short numpy vectors without allocation-heavy tricks.
"""

from __future__ import annotations

import math

import numpy as np


def project(p: np.ndarray, p_min: float, p_max: float) -> np.ndarray:
    """The distribution nearest ``p`` in shape with every entry in [p_min, p_max].

    Clipping and renormalising once can push an entry back out of bounds (clip
    [1, 0, 0] to [0.999, 0.001, 0.001], renormalise: 0.000999 < p_min); this fixes
    clipped entries at their bound and rescales the free ones until all fit (Theorem 1).
    """
    n = len(p)
    if not (n * p_min <= 1.0 + 1e-12 and n * p_max >= 1.0 - 1e-12):
        raise ValueError(f"no distribution of {n} entries fits in [{p_min}, {p_max}]")
    q = np.clip(p, p_min, p_max)
    fixed = np.zeros(n, dtype=bool)
    for _ in range(n + 1):
        total = q.sum()
        if abs(total - 1.0) <= 1e-12:
            break
        free = ~fixed
        if total > 1.0:  # shrink: entries at p_min cannot go lower
            free &= q > p_min
        else:  # grow: entries at p_max cannot go higher
            free &= q < p_max
        mass_fixed = q[~free].sum()
        mass_free = q[free].sum()
        if mass_free <= 0:
            break
        q[free] *= (1.0 - mass_fixed) / mass_free
        over, under = q > p_max, q < p_min
        q[over], q[under] = p_max, p_min
        fixed |= over | under
    return q / q.sum()


def boltzmann_update(p: np.ndarray, k: int, delta: float, kt: float, p_min: float,
                     p_max: float) -> np.ndarray:
    """Eqs. 7-8 as a Boltzmann operant update: log P[k] += delta / (K_B T), softmax,
    then project into [p_min, p_max]."""
    logp = np.log(p)
    logp[k] += delta / kt
    logp -= logp.max()
    q = np.exp(logp)
    return project(q / q.sum(), p_min, p_max)


def linear_update(p: np.ndarray, k: int, delta: float, eta: float, delta_scale: float,
                  p_min: float, p_max: float) -> np.ndarray:
    """Linear reward-penalty: P[k] grows by eta*d*(1-P[k]) for d > 0, shrinks by
    eta*|d|*P[k] for d < 0 (d = clip(delta / delta_scale, -1, 1)); the rest rescale."""
    d = min(max(delta / delta_scale, -1.0), 1.0)
    q = p.copy()
    old = q[k]
    new = old + eta * d * (1.0 - old) if d > 0 else old - eta * (-d) * old
    rest = 1.0 - old
    if rest > 0:
        q *= (1.0 - new) / rest
    else:
        q[:] = (1.0 - new) / (len(q) - 1)
    q[k] = new
    return project(q, p_min, p_max)


def greedy_index(v: np.ndarray, p: np.ndarray) -> int:
    """argmax V; ties go to the larger P, then to the lower index."""
    best = 0
    for i in range(1, len(v)):
        if v[i] > v[best] or (v[i] == v[best] and p[i] > p[best]):
            best = i
    return best


def greedy_tried(values: np.ndarray, tried: np.ndarray) -> int:
    """The learned policy's choice: the option of largest ``values`` among those tried
    (ties: lower index). A never-tried option is never chosen while any was tried; with
    none tried, the largest value overall."""
    best = -1
    for i in range(len(values)):
        if tried[i] and (best < 0 or values[i] > values[best]):
            best = i
    return best if best >= 0 else int(np.argmax(values))


def metropolis_choice(v: np.ndarray, p: np.ndarray, kt: float, u_propose: float,
                      u_accept: float) -> int:
    """Eq. 8 (SA Steps 2-3): propose a_r ~ P; accept it when u < exp((V[r] - V[g])/K_B T),
    else take a_g = argmax V. ``kt`` = 0 is greedy."""
    g = greedy_index(v, p)
    if kt <= 0.0:
        return g
    r = int(np.searchsorted(np.cumsum(p), u_propose, side="right"))
    r = min(r, len(p) - 1)
    if r == g:
        return g
    return r if u_accept < math.exp(min(0.0, (v[r] - v[g]) / kt)) else g


def entropy(p: np.ndarray) -> float:
    """Shannon entropy in nats."""
    q = p[p > 0]
    return float(-(q * np.log(q)).sum())


def temperature(kt0: float, lam: float, step: int, t_min: float) -> float:
    """Isometric cooling T_n = lambda^n T_0, floored at ``t_min``."""
    return max(t_min, kt0 * lam**step)
