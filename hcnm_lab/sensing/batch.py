"""Many copies of one scene stepped in one compiled call: the step of the vectorized
Gymnasium env (:class:`hcnm_lab.gym.NavVectorEnv`).

:func:`play_many` starts each copy's behaviour and plays it, reading the sensor where it
ends (:func:`hcnm_lab.sensing.kernels.play_and_read`, one copy after the other: the same
ticks, poses and readings as the engine's own call). A copy whose behaviour comes to a
tick the kernel is unsure of (``DEFER``) is put back as it was before the step, for the
engine to play in Python. :func:`grade_many` turns each reading into what the single env
returns: the reward, the orientation function's reinforcement of the behaviour with the
error of the sub-task observed before it (:meth:`hcnm_lab.learning.orientation.Orientation.
reinforcement`, the same float operations in the same order, laid out in
:data:`ORIENTATION`), and the observation, looked up by the features' code and the
target's near bit in a table the env fills from :class:`~hcnm_lab.sensing.states.
StateSpace` (a key not yet in it is left to Python, once).

One difference: the target's distance is numba's ``hypot`` (the C library's), the single
env's CPython's own, and the two differ in the last bit for about 1 pair in 200, so the
rewards agree to a few units in the last place rather than bit for bit (the motion, the
readings and the discrete observations do not depend on it).
"""

from __future__ import annotations

import math

from hcnm_lab.core.compiled import kernel
from hcnm_lab.engine.kernels import ARRIVED, DEFER, DYNAMIC, STATIC, TIMED_OUT
from hcnm_lab.sensing.kernels import play_and_read
from hcnm_lab.sensing.states import ALL
from hcnm_lab.sensing.states import DYNAMIC as DYNAMIC_TASK
from hcnm_lab.sensing.states import STATIC as STATIC_TASK

#: The numbers :func:`grade_many` takes, in this order: Eq. 5's gain and error weight,
#: the error's weights, its distances (:class:`~hcnm_lab.learning.orientation.
#: Orientation`), the danger threshold (Eq. 23), the tick, the goal and the target's
#: near distance (``subtasks.target_near``).
ORIENTATION = ("gamma", "zeta", "w_head", "w_obs", "w_danger", "d_0", "d_m_static",
               "d_m_dynamic", "d_s", "theta_ds", "dt", "gx", "gy", "target_near")


@kernel(nogil=True)
def play_many(skip, actions, cmds, st, t, rows, decision, codes, timed_out, before,
              traj, consts, dyn, bodies, verts, gi, gf, segs, sensor_consts,
              sensor_bodies, moving, levels, out):  # pragma: no cover - compiled
    """Start action ``actions[i]`` (``cmds[a]``: turn, advance, wait ticks) of every
    copy ``i`` not to ``skip`` and play it (:meth:`hcnm_lab.engine.sim.Engine.begin`,
    then :func:`play_and_read`): ``st`` (copies, 13) is each copy's kernel state
    (:meth:`hcnm_lab.engine.sim.Engine.pack`), ``t``, ``rows`` and ``decision`` its
    tick, trajectory rows and decision; ``codes`` and ``timed_out`` get the outcome,
    ``out`` (copies, 10) the reading. A copy that ends in ``DEFER`` is put back as it was
    (``before`` keeps its state while it plays). The other arguments are the scene's
    (:meth:`hcnm_lab.engine.sim.Engine.kernel_args`), shared by the copies. Returns how
    many copies deferred, or -1 (and plays nothing) when an action is not an index of
    ``cmds``."""
    for i in range(st.shape[0]):
        if not skip[i] and (actions[i] < 0 or actions[i] >= cmds.shape[0]):
            return -1
    deferred = 0
    for i in range(st.shape[0]):
        if skip[i]:
            continue
        row = st[i]
        for j in range(13):
            before[j] = row[j]
        a = actions[i]
        row[3] = cmds[a, 0]
        row[4] = cmds[a, 1]
        row[5] = cmds[a, 2]
        row[7] = 0.0
        row[11] = row[0]
        row[12] = row[1]
        code, tick, n, late = play_and_read(row, t[i], rows[i], decision[i] + 1, traj,
                                            consts, dyn, bodies, verts, gi, gf, segs,
                                            sensor_consts, sensor_bodies, moving, levels,
                                            out[i])
        codes[i] = code
        if code == DEFER:
            for j in range(13):
                row[j] = before[j]
            deferred += 1
            continue
        decision[i] += 1
        t[i] = tick
        rows[i] = n
        timed_out[i] = late
    return deferred


@kernel(nogil=True)
def _error(kind, o, d, p):  # pragma: no cover - compiled
    """:meth:`~hcnm_lab.learning.orientation.Orientation.error` of sub-task ``kind`` at
    reading ``o`` (a row of :func:`play_many`'s ``out``), the target ``d`` away."""
    e = d / p[5] + p[2] * abs(o[6]) / math.pi
    if kind in (STATIC_TASK, ALL):
        e += p[3] * min(max((p[6] - min(o[0], o[1], o[2])) / (p[6] - p[8]), 0.0), 1.0)
    if kind in (DYNAMIC_TASK, ALL):
        e += p[3] * min(max((p[7] - min(o[3], o[4], o[5])) / (p[7] - p[8]), 0.0), 1.0)
        td = o[7]
        if td == td and abs(td) >= p[9]:
            e += p[4]
    return e


@kernel(nogil=True)
def observe_many(which, n, st, out, p, table_obs, table_kind, dist, kind, e0,
                 obs):  # pragma: no cover - compiled
    """The observation of each copy ``which[:n]`` from its reading (``table_obs`` and
    ``table_kind`` by key: the features' code in ``out[i, 9]`` times 2, plus 1 when the
    target is within ``target_near``; -1: not known yet), its sub-task and that sub-task's
    error (:func:`_error`), and the target's distance. Returns how many it could not
    observe; their indices are moved to the front of ``which``."""
    gx, gy, near = p[11], p[12], p[13]
    missing = 0
    for k in range(n):
        i = which[k]
        d = math.hypot(gx - st[i, 0], gy - st[i, 1])
        dist[i] = d
        key = int(out[i, 9]) * 2 + (1 if d <= near else 0)
        task = table_kind[key]
        if task < 0:
            which[missing] = i
            missing += 1
            continue
        obs[i] = table_obs[key]
        kind[i] = task
        e0[i] = _error(task, out[i], d, p)
    return missing


@kernel(nogil=True)
def grade_many(skip, codes, timed_out, st, t, out, p, table_obs, table_kind, dist, kind,
               e0, obs, reward, terminated, truncated, ticks, collided, sim_time, collisions,
               which, resets):  # pragma: no cover - compiled
    """What each copy's step returns after :func:`play_many`: reward (the single env's:
    delta = phi(t) - phi(t+1), phi(t+1) 1 on a collision, 0 on arrival),
    ``terminated``, ``truncated``, the infos (the behaviour's ``ticks``, ``collided``,
    the copy's ``sim_time`` and ``collisions``), then its observation
    (:func:`observe_many`). A copy to ``skip`` played nothing: its index goes to
    ``resets`` (for its reset), its reward is 0 and its flags False; every ``skip``
    becomes whether the copy's episode ended. Returns how many keys were not known (the
    copies in ``which``) and how many copies are in ``resets``."""
    gamma, zeta, dt, gx, gy = p[0], p[1], p[10], p[11], p[12]
    n, m = 0, 0
    for i in range(st.shape[0]):
        if skip[i]:
            resets[m] = i
            m += 1
            reward[i] = 0.0
            terminated[i] = truncated[i] = collided[i] = skip[i] = False
            ticks[i] = 0
            continue
        code = codes[i]
        e_0 = e0[i]
        hit = code in (STATIC, DYNAMIC)
        if hit:
            phi1 = 1.0
        elif code == ARRIVED:
            phi1 = 0.0
        else:
            d = math.hypot(gx - st[i, 0], gy - st[i, 1])
            e1 = _error(kind[i], out[i], d, p)
            duration = st[i, 7] * dt
            de_dt = (e1 - e_0) / duration if duration > 0 else 0.0
            phi1 = abs(math.tanh(gamma * (de_dt + zeta * e1)))
        reward[i] = abs(math.tanh(gamma * (0.0 + zeta * e_0))) - phi1
        terminated[i] = code == ARRIVED
        truncated[i] = code == TIMED_OUT or (hit and timed_out[i])
        skip[i] = terminated[i] or truncated[i]
        ticks[i] = int(st[i, 7])
        collided[i] = hit
        sim_time[i] = t[i] * dt
        collisions[i] = int(st[i, 9])
        which[n] = i
        n += 1
    return observe_many(which, n, st, out, p, table_obs, table_kind, dist, kind, e0,
                        obs), m
