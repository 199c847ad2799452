"""The CNM's equations as pure functions (Eqs. 4, 7-8, 10-12; docs/model.md §4).

Small arrays (3 to 20 entries) are updated one decision at a time, so these work on
Python floats, short numpy vectors and, for the projection, a compiled loop that adds in
NumPy's order (the results are the NumPy expressions', bit for bit; a test holds them
to the plain NumPy versions).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from hcnm_lab.core.compiled import kernel


def project(p: np.ndarray, p_min: float, p_max: float) -> np.ndarray:
    """The distribution nearest ``p`` in shape with every entry in [p_min, p_max].

    Clipping and renormalising once can push an entry back out of bounds (clip
    [1, 0, 0] to [0.999, 0.001, 0.001], renormalise: 0.000999 < p_min); this fixes
    clipped entries at their bound and rescales the free ones until all fit (Theorem 1).
    Compiled (:func:`_project`), with NumPy's own summation order, so the floats are
    those of the NumPy expressions it replaced.
    """
    n = len(p)
    if not (n * p_min <= 1.0 + 1e-12 and n * p_max >= 1.0 - 1e-12):
        raise ValueError(f"no distribution of {n} entries fits in [{p_min}, {p_max}]")
    q = np.empty(n)
    _project(np.asarray(p, dtype=float), float(p_min), float(p_max), False, q)
    return q


def boltzmann_update(p: np.ndarray, k: int, delta: float, kt: float, p_min: float,
                     p_max: float, out: np.ndarray | None = None) -> np.ndarray:
    """Eqs. 7-8 as a Boltzmann operant update: log P[k] += delta / (K_B T), softmax,
    then project into [p_min, p_max]. Written into ``out`` when given (``p`` itself,
    for an update in place), else into a new array; returned."""
    logp = np.log(p)  # NumPy's log and exp (not libm's: they differ in the last bit)
    _lift(logp, k, delta / kt)
    np.exp(logp, out=logp)
    if out is None:
        out = logp
    _project(logp, float(p_min), float(p_max), True, out)
    return out


@kernel(nogil=True)
def _lift(logp, k, d):  # pragma: no cover - compiled
    """``logp[k] += d``, then ``logp -= max(logp)``, in place: the floats of the NumPy
    expressions (the max as Python's ``max`` takes it, the first of equal maxima)."""
    logp[k] += d
    m = logp[0]
    for i in range(1, logp.shape[0]):
        if logp[i] > m:
            m = logp[i]
    for i in range(logp.shape[0]):
        logp[i] -= m


@kernel(nogil=True)
def _np_sum(a, n):  # pragma: no cover - compiled
    """``a[:n].sum()`` as NumPy adds it (pairwise, eight accumulators), bit for bit."""
    if n < 8:
        r = -0.0
        for i in range(n):
            r += a[i]
        return r
    if n <= 128:
        acc = a[:8].copy()
        i = 8
        while i < n - n % 8:
            for j in range(8):
                acc[j] += a[i + j]
            i += 8
        res = ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]))
        while i < n:
            res += a[i]
            i += 1
        return res
    n2 = n // 2
    n2 -= n2 % 8
    return _np_sum(a, n2) + _np_sum(a[n2:], n - n2)


@kernel(nogil=True)
def _masked_sum(q, mask, want, buf):  # pragma: no cover - compiled
    """``q[mask == want].sum()`` as NumPy computes it."""
    m = 0
    for i in range(q.shape[0]):
        if mask[i] == want:
            buf[m] = q[i]
            m += 1
    return _np_sum(buf, m)


@kernel(nogil=True)
def _project(p, p_min, p_max, normalise, q):  # pragma: no cover - compiled
    """:func:`project` of ``p`` (of ``p / p.sum()`` first when ``normalise``), written
    into ``q`` (which may be ``p``)."""
    n = p.shape[0]
    if normalise:
        t = _np_sum(p, n)
        for i in range(n):
            q[i] = p[i] / t
    else:
        for i in range(n):
            q[i] = p[i]
    for i in range(n):  # np.clip
        q[i] = min(max(q[i], p_min), p_max)
    if abs(_np_sum(q, n) - 1.0) > 1e-12:  # most updates stay inside the bounds
        _fit(q, p_min, p_max)
    t = _np_sum(q, n)
    for i in range(n):
        q[i] = q[i] / t


@kernel(nogil=True)
def _fit(q, p_min, p_max):  # pragma: no cover - compiled
    """:func:`project`'s loop, in place: fix clipped entries at their bound and rescale
    the free ones until the sum is 1."""
    n = q.shape[0]
    fixed = np.zeros(n, dtype=np.bool_)
    free = np.empty(n, dtype=np.bool_)
    buf = np.empty(n)
    for _ in range(n + 1):
        total = _np_sum(q, n)
        if abs(total - 1.0) <= 1e-12:
            break
        for i in range(n):  # shrink: entries at p_min cannot go lower; grow: at p_max
            free[i] = (not fixed[i]) and (q[i] > p_min if total > 1.0 else q[i] < p_max)
        mass_fixed = _masked_sum(q, free, False, buf)
        mass_free = _masked_sum(q, free, True, buf)
        if mass_free <= 0:
            break
        scale = (1.0 - mass_fixed) / mass_free
        for i in range(n):
            if free[i]:
                q[i] *= scale
        for i in range(n):
            if q[i] > p_max:
                q[i] = p_max
                fixed[i] = True
            elif q[i] < p_min:
                q[i] = p_min
                fixed[i] = True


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


class Uniforms:
    """``rng.random()`` as Python floats, two at a time, drawn ``n`` at a time: the same
    numbers in the same order (NumPy fills an array with the doubles that single calls
    return), at about 0.15 us a pair instead of 0.65. It pickles and copies with its
    generator and the numbers drawn but not yet taken, so a copied learner goes on as the
    original would.

    Args:
        rng: The generator; nothing else should draw from it.
        n: How many numbers to draw at a time.
    """

    __slots__ = ("rng", "n", "_buf", "_i")

    def __init__(self, rng: np.random.Generator, n: int = 1024):
        self.rng, self.n = rng, int(n)
        self._buf: list[float] = []
        self._i = 0

    def pair(self) -> tuple[float, float]:
        """The next two numbers."""
        i, buf = self._i, self._buf
        if i + 2 > len(buf):
            buf = self._buf = buf[i:] + self.rng.random(self.n).tolist()
            i = 0
        self._i = i + 2
        return buf[i], buf[i + 1]


@kernel(nogil=True)
def greedy_index(v, p):  # pragma: no cover - compiled
    """argmax V; ties go to the larger P, then to the lower index (arrays; compiled, so
    :func:`_metropolis` takes it as it is)."""
    best = 0
    for i in range(1, v.shape[0]):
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
    else take a_g = argmax V (:func:`greedy_index`). ``kt`` = 0 is greedy. Compiled
    (:func:`_metropolis`): a test holds it to the NumPy expressions."""
    return _metropolis(v, p, float(kt), float(u_propose), float(u_accept))


@kernel(nogil=True)
def _metropolis(v, p, kt, u_propose, u_accept):  # pragma: no cover - compiled
    """:func:`metropolis_choice`: r = searchsorted(cumsum(P), u, side="right") with the
    cumulative sums added in order, as np.cumsum does; and libm's exp, which Python's
    math.exp calls too, so the same choices."""
    n = v.shape[0]
    g = greedy_index(v, p)
    if kt <= 0.0:
        return g
    r = 0
    acc = 0.0
    for i in range(n):
        acc += p[i]
        if acc > u_propose:
            break
        r += 1
    if r > n - 1:
        r = n - 1
    if r == g:
        return g
    x = (v[r] - v[g]) / kt
    return r if u_accept < math.exp(x if x < 0.0 else 0.0) else g  # min(0.0, x)


def entropy(p: np.ndarray) -> float:
    """Shannon entropy in nats."""
    q = p[p > 0]
    return float(-(q * np.log(q)).sum())


def entropies(ps: Sequence[np.ndarray]) -> list[float]:
    """``[entropy(p) for p in ps]``, the same floats, with one NumPy call for the
    distributions of one length that have no zero entry: a row's log, product and sum are
    each the row's alone (a test holds them equal)."""
    out = [0.0] * len(ps)
    by_length: dict[int, list[int]] = {}
    for i, p in enumerate(ps):
        by_length.setdefault(len(p), []).append(i)
    for idx in by_length.values():
        rows = np.stack([ps[i] for i in idx])
        if (rows > 0).all():
            vals = (-(rows * np.log(rows)).sum(axis=1)).tolist()
        else:
            vals = [entropy(ps[i]) for i in idx]
        for i, v in zip(idx, vals, strict=True):
            out[i] = v
    return out


def temperature(kt0: float, lam: float, step: int, t_min: float) -> float:
    """Isometric cooling T_n = lambda^n T_0, floored at ``t_min``."""
    return max(t_min, kt0 * lam**step)
