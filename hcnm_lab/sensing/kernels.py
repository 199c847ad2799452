"""Compiled geometry kernels for the hot path (numba, cached to disk).

Sector sensing runs at every decision; as numpy expressions over a few dozen segments it
cost ~100 us of call overhead, compiled it costs a few microseconds. Each kernel has a
plain-geometry reference in the tests. :func:`play_and_read` is a decision's one call on
the event engine: the behaviour (the engine's kernel), the reading where it ends and the
grading of its features (:func:`discretize`).
"""

from __future__ import annotations

import math

import numpy as np

from hcnm_lab.core.compiled import kernel
from hcnm_lab.engine.kernels import DEFER, body_dist2, run_disk, warm_up_cases

INF = math.inf


@kernel(nogil=True)
def _half_plane(c, d, lo, hi):  # pragma: no cover - compiled
    """[lo, hi] cut to the parameters t where c + d t >= 0 (empty: lo > hi)."""
    if d > 0.0:
        lo = max(lo, -c / d)
    elif d < 0.0:
        hi = min(hi, -c / d)
    elif c < 0.0:
        return 1.0, 0.0
    return lo, hi


@kernel(nogil=True)
def sector_segments(segs, x, y, cx, sx, reach, out):  # pragma: no cover - compiled
    """Per sector, the least distance from (x, y) to the segments' parts inside it.

    Args:
        segs: (n, 4) float array of x1, y1, x2, y2.
        x, y: Sensor origin.
        cx, sx: (k, 2) cos and sin of each sector's (start, end) bound, counter-clockwise,
            each sector narrower than 180 degrees.
        reach: Segments whose bounding box is farther than this are skipped.
        out: (k,) array written with the distances (inf when nothing is inside).

    A sector is the intersection of two half-planes through (x, y), so a segment's part
    inside it is one parameter interval [lo, hi]; its nearest point is the clipped
    projection of (x, y) onto the segment.
    """
    k = out.shape[0]
    for j in range(k):
        out[j] = INF
    for i in range(segs.shape[0]):
        x1 = segs[i, 0]
        y1 = segs[i, 1]
        x2 = segs[i, 2]
        y2 = segs[i, 3]
        if (min(x1, x2) - x > reach or x - max(x1, x2) > reach
                or min(y1, y2) - y > reach or y - max(y1, y2) > reach):
            continue
        ax = x1 - x
        ay = y1 - y
        dx = x2 - x1
        dy = y2 - y1
        dd = dx * dx + dy * dy
        tp = -(ax * dx + ay * dy) / dd if dd > 0.0 else 0.0
        for j in range(k):
            # cross(u0, P(t)) >= 0, then cross(P(t), u1) >= 0
            lo, hi = _half_plane(cx[j, 0] * ay - sx[j, 0] * ax,
                                 cx[j, 0] * dy - sx[j, 0] * dx, 0.0, 1.0)
            lo, hi = _half_plane(ax * sx[j, 1] - ay * cx[j, 1],
                                 dx * sx[j, 1] - dy * cx[j, 1], lo, hi)
            if lo > hi:
                continue
            t = min(max(tp, lo), hi)
            px = ax + t * dx
            py = ay + t * dy
            dist = math.sqrt(px * px + py * py)
            if dist < out[j]:
                out[j] = dist


@kernel(nogil=True)
def sector_disks(cxs, cys, radii, x, y, heading, lo_ang, hi_ang, cx, sx, out):  # pragma: no cover
    """Per sector, the least distance from (x, y) to the disks' parts inside it.

    A disk whose centre lies in the sector is nearest along the centre's direction;
    otherwise its nearest point in the sector lies on one of the two bounding rays. An
    entry of negative radius is not a disk (a polygon body) and is skipped.
    """
    k = out.shape[0]
    for j in range(k):
        out[j] = INF
    for i in range(cxs.shape[0]):
        r = radii[i]
        if r < 0.0:
            continue
        px = cxs[i] - x
        py = cys[i] - y
        dc = math.sqrt(px * px + py * py)
        b = math.atan2(py, px) - heading
        b = (b + math.pi) % (2.0 * math.pi) - math.pi
        for j in range(k):
            if lo_ang[j] <= b <= hi_ang[j]:
                dist = max(dc - r, 0.0)
            else:
                dist = INF
                for e in range(2):
                    ux = cx[j, e]
                    uy = sx[j, e]
                    proj = px * ux + py * uy
                    perp = abs(px * uy - py * ux)
                    if perp <= r:
                        half = math.sqrt(r * r - perp * perp)
                        if proj + half >= 0.0:
                            dist = min(dist, max(proj - half, 0.0))
            if dist < out[j]:
                out[j] = dist


@kernel(nogil=True)
def _bound_directions(bounds, heading, cx, sx):  # pragma: no cover - compiled
    """cos and sin of each sector bound (relative to the heading) turned by ``heading``."""
    for j in range(bounds.shape[0]):
        for e in range(2):
            a = bounds[j, e] + heading
            cx[j, e] = math.cos(a)
            sx[j, e] = math.sin(a)


@kernel(nogil=True)
def body_edges(dyn_x, dyn_y, dyn_h, bodies, verts, edges):  # pragma: no cover - compiled
    """The polygon bodies' edges in the world: row k of ``edges`` (n, 4) runs from
    vertex k of ``verts`` to the next of its body's ring; mover i's rows are
    ``bodies[i, 1]`` to ``bodies[i, 2]``, placed at (dyn_x[i], dyn_y[i]) and turned by
    dyn_h[i] if ``bodies[i, 3]`` (see :meth:`hcnm_lab.engine.world.Scene.mover_bodies`)."""
    for i in range(dyn_x.shape[0]):
        a = int(bodies[i, 1])
        b = int(bodies[i, 2])
        c = 1.0
        s = 0.0
        if bodies[i, 3] != 0.0:
            c = math.cos(dyn_h[i])
            s = math.sin(dyn_h[i])
        for k in range(a, b):
            j = k + 1 if k + 1 < b else a
            edges[k, 0] = dyn_x[i] + c * verts[k, 0] - s * verts[k, 1]
            edges[k, 1] = dyn_y[i] + s * verts[k, 0] + c * verts[k, 1]
            edges[k, 2] = dyn_x[i] + c * verts[j, 0] - s * verts[j, 1]
            edges[k, 3] = dyn_y[i] + s * verts[j, 0] + c * verts[j, 1]


@kernel(nogil=True)
def _body_dist2(x, y, dyn_x, dyn_y, dyn_h, bodies, verts, i):  # pragma: no cover
    """Squared distance from (x, y) to mover i's polygon body (0 inside)."""
    return body_dist2(x, y, dyn_x[i], dyn_y[i], dyn_h[i], bodies[i, 3] != 0.0, verts,
                      int(bodies[i, 1]), int(bodies[i, 2]))


@kernel(nogil=True)
def _sector_bodies(x, y, dyn_x, dyn_y, dyn_h, bodies, verts, reach, cx, sx,
                   out):  # pragma: no cover - compiled
    """Lower ``out`` (per sector) to the least distance from (x, y) to the polygon
    bodies' parts inside it: their edges' (:func:`sector_segments`), or 0 in every
    sector when (x, y) lies inside a body."""
    edges = np.empty((verts.shape[0], 4))
    body_edges(dyn_x, dyn_y, dyn_h, bodies, verts, edges)
    ds = np.empty(out.shape[0])
    sector_segments(edges, x, y, cx, sx, reach, ds)
    for i in range(dyn_x.shape[0]):
        if bodies[i, 1] < bodies[i, 2] and _body_dist2(x, y, dyn_x, dyn_y, dyn_h, bodies,
                                                       verts, i) == 0.0:
            ds[:] = 0.0
    for j in range(out.shape[0]):
        out[j] = min(out[j], ds[j])


@kernel(nogil=True)
def _nearest_mover(x, y, r, dyn_x, dyn_y, dyn_h, bodies, verts,
                   moving):  # pragma: no cover - compiled
    """The index of the nearest moving mover and its clearance (-1 and inf: none): a
    disk's ``hypot(mover - robot) - radius - r``, a polygon's distance - r."""
    best, best_clear = -1, INF
    for i in range(dyn_x.shape[0]):
        if not moving[i]:
            c = INF
        elif bodies[i, 1] == bodies[i, 2]:
            c = math.hypot(dyn_x[i] - x, dyn_y[i] - y) - bodies[i, 0] - r
        else:
            c = math.sqrt(_body_dist2(x, y, dyn_x, dyn_y, dyn_h, bodies, verts, i)) - r
        if best < 0 or c < best_clear:  # np.argmin: the first of equal minima
            best, best_clear = i, c
    return best, best_clear


@kernel(nogil=True)
def wrap_angle(a):  # pragma: no cover - compiled
    """``a`` wrapped to (-pi, pi], as :func:`hcnm_lab.sensing.sensor.wrap_angle`: the
    remainder ``fmod`` is exact, so every implementation gives the same float."""
    a = np.fmod(a + math.pi, 2.0 * math.pi)
    if a <= 0.0:
        a += 2.0 * math.pi
    return a - math.pi


#: Where :func:`read_sectors`' ``consts`` holds each value: the reach, range and body
#: radius, the goal's x and y, 1.0 when the movers' sectors have their own bounds, then
#: the sector bounds (3, 2), the movers' sector bounds (3, 2), and their low and high
#: angles (3 each).
REACH, RANGE, RADIUS, GOAL_X, GOAL_Y, OWN_BOUNDS = range(6)
BOUNDS, MOVER_BOUNDS, LO, HI = 6, 12, 18, 21


@kernel(nogil=True)
def read_sectors(segs, x, y, heading, t, consts, tracks, bodies, verts, moving,
                 out):  # pragma: no cover - compiled
    """One reading of :meth:`hcnm_lab.sensing.sensor.Sensor.read`, in one call.

    The movers are their tracks (``tracks``: (ticks, m, 3) x, y and heading, as the
    engine keeps them), read at row ``t``, and their bodies: per mover (m, 4) its disk
    radius (-1 for a polygon body) and the rows of its polygon in ``verts`` with whether
    it turns (as :meth:`hcnm_lab.engine.world.Scene.mover_bodies`). ``consts`` is the
    sensor's constants, laid out as :data:`REACH` to :data:`HI` say (few arguments: each
    costs a call time).

    Writes ``out`` with the static clearances (left, front, right) then the moving ones,
    each capped at the range, the target's bearing theta, theta_d (NaN when no moving
    mover is in range) and the index of the nearest moving mover (-1: none), and returns
    that index and its clearance (-1 and inf when there is none). For disks, the same
    floats as the NumPy expressions it replaced: the sector bounds' cos and sin, then
    :func:`sector_segments` and :func:`sector_disks`, then ``hypot(mover - robot) -
    radius - r``; polygon bodies are read from their edges (:func:`_sector_bodies`).
    """
    reach, sensor_range, r = consts[REACH], consts[RANGE], consts[RADIUS]
    bounds = consts[BOUNDS:MOVER_BOUNDS].reshape((3, 2))
    out[6] = wrap_angle(math.atan2(consts[GOAL_Y] - y, consts[GOAL_X] - x) - heading)
    out[7] = math.nan
    out[8] = -1.0
    cx = np.empty((3, 2))
    sx = np.empty((3, 2))
    _bound_directions(bounds, heading, cx, sx)
    st = np.empty(3)
    sector_segments(segs, x, y, cx, sx, reach, st)
    for j in range(3):
        out[j] = min(st[j] - r, sensor_range)
    n = tracks.shape[1]
    if n == 0:
        for j in range(3):
            out[3 + j] = min(INF - r, sensor_range)
        return -1, INF
    mx, my, mh = tracks[t, :, 0], tracks[t, :, 1], tracks[t, :, 2]
    if consts[OWN_BOUNDS] != 0.0:
        _bound_directions(consts[MOVER_BOUNDS:LO].reshape((3, 2)), heading, cx, sx)
    dy = np.empty(3)
    sector_disks(mx, my, bodies[:, 0], x, y, heading, consts[LO:HI], consts[HI:HI + 3], cx,
                 sx, dy)
    if verts.shape[0] > 0:
        _sector_bodies(x, y, mx, my, mh, bodies, verts, reach, cx, sx, dy)
    for j in range(3):
        out[3 + j] = min(dy[j] - r, sensor_range)
    k, clear = _nearest_mover(x, y, r, mx, my, mh, bodies, verts, moving)
    if k >= 0 and clear <= sensor_range:
        out[7] = wrap_angle(mh[k] - heading)
    out[8] = k
    return k, clear


#: Where :func:`discretize`'s ``levels`` holds each threshold: the static near and very
#: near distances, the movers' near distance, theta's zero band, theta_d's danger angle,
#: the number of theta values (2 or 3) and of static levels (2 or 3).
NEAR_STATIC, VERY_NEAR_STATIC, NEAR_DYNAMIC, THETA_ZERO, THETA_DS, N_THETA, N_STATIC = range(7)


@kernel(nogil=True)
def discretize(out, levels):  # pragma: no cover - compiled
    """The discrete features of the reading in ``out`` (:func:`read_sectors`) but the
    target's distance, as one code: the mixed-radix number of s_l, s_f, s_r, d_l, d_f,
    d_r, theta_d (heading danger, Eq. 23) and theta, each as
    :meth:`hcnm_lab.sensing.states.StateSpace.features` grades it (the same comparisons
    of the same floats). -1 when ``levels`` is empty (a feature the kernel does not
    grade: ``danger: course``)."""
    if levels.shape[0] == 0:
        return -1
    ds, vn, dm = levels[NEAR_STATIC], levels[VERY_NEAR_STATIC], levels[NEAR_DYNAMIC]
    three = levels[N_STATIC] == 3.0
    code = 0
    for j in range(3):
        v = out[j]
        if three:
            code = code * 3 + (1 if v <= ds else 0) + (1 if v <= vn else 0)
        else:
            code = code * 2 + (1 if v <= ds else 0)
    for j in range(3, 6):
        code = code * 2 + (1 if out[j] <= dm else 0)
    td = out[7]
    code = code * 2 + (1 if td == td and abs(td) >= levels[THETA_DS] else 0)
    th = out[6]
    if levels[N_THETA] == 3.0:
        theta = 0 if abs(th) <= levels[THETA_ZERO] else (1 if th > 0 else 2)
        return code * 3 + theta
    return code * 2 + (0 if abs(th) <= levels[THETA_ZERO] else 1)


@kernel(nogil=True)
def play_and_read(st, t, n, decision, traj, consts, dyn, bodies, verts, gi, gf, segs,
                  sensor_consts, sensor_bodies, moving, levels,
                  out):  # pragma: no cover - compiled
    """:func:`hcnm_lab.engine.kernels.run_disk`, then, unless it deferred, the reading
    (:func:`read_sectors`) where the robot stopped, with the movers at that tick (the
    round's last row past its limit, as the engine's ``row``), and its features' code
    (:func:`discretize`, in ``out[9]``): a decision's one compiled call
    (:meth:`hcnm_lab.engine.sim.Engine.read_after`). The movers' tracks and polygons are
    the engine's ``dyn`` and ``verts``; ``segs`` is every static edge."""
    code, t, n, timed_out = run_disk(st, t, n, decision, traj, consts, dyn, bodies, verts,
                                     gi, gf)
    if code != DEFER:
        limit = int(consts[0])
        read_sectors(segs, st[0], st[1], st[2], t if t < limit else limit, sensor_consts,
                     dyn, sensor_bodies, verts, moving, out)
        out[9] = discretize(out, levels)
    return code, t, n, timed_out


def warm_up() -> None:
    """Compile (or load from cache) every kernel once, outside any timed region."""
    segs = np.zeros((1, 4))
    segs[0, 2] = 1.0
    c = np.ones((3, 2))
    out = np.zeros(3)
    sector_segments(segs, 0.0, 0.0, c, c, 1.0, out)
    v = np.zeros(1)
    sector_disks(v, v, v + 1, 0.0, 0.0, 0.0, out, out, c, c, out.copy())
    consts = np.ones(HI + 3)
    consts[:OWN_BOUNDS + 1] = (1.0, 1.0, 0.1, 1.0, 1.0, 0.0)
    square = np.array([[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]])
    for bodies, verts in ((np.array([[0.1, 0.0, 0.0, 1.0]]), np.zeros((0, 2))),
                          (np.array([[-1.0, 0.0, 4.0, 1.0]]), square)):
        tracks = np.zeros((2, 1, 3))  # the movers' x, y and heading: (ticks, m, 3)
        read_sectors(segs, 0.0, 0.0, 0.0, 1, consts, tracks, bodies, verts,
                     np.ones(1, dtype=np.bool_), np.zeros(9))
    for st, args in warm_up_cases():  # the engine's, through the fused call
        bodies = args[2]
        moving = np.ones(bodies.shape[0], dtype=np.bool_)
        for levels in (np.array([0.5, 0.25, 0.5, 0.1, 1.0, 3.0, 3.0]), np.zeros(0)):
            play_and_read(st, 0, 0, 0, np.zeros((12, 6)), *args, segs, consts, bodies,
                          moving, levels, np.zeros(10))
