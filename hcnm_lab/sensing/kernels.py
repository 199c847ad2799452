"""Compiled geometry kernels for the hot path (numba, cached to disk).

Sector sensing runs at every decision; as numpy expressions over a few dozen segments it
cost ~100 us of call overhead, compiled it costs a few microseconds. Each kernel has a plain-geometry reference in the tests.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

INF = math.inf


@njit(cache=True, nogil=True)
def _half_plane(c, d, lo, hi):  # pragma: no cover - compiled
    """[lo, hi] cut to the parameters t where c + d t >= 0 (empty: lo > hi)."""
    if d > 0.0:
        lo = max(lo, -c / d)
    elif d < 0.0:
        hi = min(hi, -c / d)
    elif c < 0.0:
        return 1.0, 0.0
    return lo, hi


@njit(cache=True, nogil=True)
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


@njit(cache=True, nogil=True)
def sector_disks(cxs, cys, radii, x, y, heading, lo_ang, hi_ang, cx, sx, out):  # pragma: no cover
    """Per sector, the least distance from (x, y) to the disks' parts inside it.

    A disk whose centre lies in the sector is nearest along the centre's direction;
    otherwise its nearest point in the sector lies on one of the two bounding rays.
    """
    k = out.shape[0]
    for j in range(k):
        out[j] = INF
    for i in range(cxs.shape[0]):
        px = cxs[i] - x
        py = cys[i] - y
        r = radii[i]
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


@njit(cache=True, nogil=True)
def _bound_directions(bounds, heading, cx, sx):  # pragma: no cover - compiled
    """cos and sin of each sector bound (relative to the heading) turned by ``heading``."""
    for j in range(bounds.shape[0]):
        for e in range(2):
            a = bounds[j, e] + heading
            cx[j, e] = math.cos(a)
            sx[j, e] = math.sin(a)


@njit(cache=True, nogil=True)
def read_sectors(segs, x, y, heading, bounds, mover_bounds, own_mover_bounds, reach,
                 sensor_range, r, dyn_x, dyn_y, dyn_r, lo_ang, hi_ang, moving,
                 out):  # pragma: no cover - compiled
    """One reading of :meth:`hcnm_lab.sensing.sensor.Sensor.read`, in one call.

    Writes ``out`` with the static clearances (left, front, right) then the moving ones,
    each capped at ``sensor_range``, and returns the index of the nearest moving mover
    and its clearance (-1 and inf when there is none). The same floats as the NumPy
    expressions it replaced: the sector bounds' cos and sin, then :func:`sector_segments`
    and :func:`sector_disks`, then ``hypot(mover - robot) - radius - r``.
    """
    cx = np.empty((3, 2))
    sx = np.empty((3, 2))
    _bound_directions(bounds, heading, cx, sx)
    st = np.empty(3)
    sector_segments(segs, x, y, cx, sx, reach, st)
    for j in range(3):
        out[j] = min(st[j] - r, sensor_range)
    n = dyn_x.shape[0]
    if n == 0:
        for j in range(3):
            out[3 + j] = min(INF - r, sensor_range)
        return -1, INF
    if own_mover_bounds:
        _bound_directions(mover_bounds, heading, cx, sx)
    dy = np.empty(3)
    sector_disks(dyn_x, dyn_y, dyn_r, x, y, heading, lo_ang, hi_ang, cx, sx, dy)
    for j in range(3):
        out[3 + j] = min(dy[j] - r, sensor_range)
    best, best_clear = -1, INF
    for i in range(n):
        c = math.hypot(dyn_x[i] - x, dyn_y[i] - y) - dyn_r[i] - r if moving[i] else INF
        if best < 0 or c < best_clear:  # np.argmin: the first of equal minima
            best, best_clear = i, c
    return best, best_clear


def warm_up() -> None:
    """Compile (or load from cache) every kernel once, outside any timed region."""
    segs = np.zeros((1, 4))
    segs[0, 2] = 1.0
    c = np.ones((3, 2))
    out = np.zeros(3)
    sector_segments(segs, 0.0, 0.0, c, c, 1.0, out)
    v = np.zeros(1)
    sector_disks(v, v, v + 1, 0.0, 0.0, 0.0, out, out, c, c, out.copy())
    read_sectors(segs, 0.0, 0.0, 0.0, c, c, False, 1.0, 1.0, 0.1, v, v, v + 1, out, out,
                 np.ones(1, dtype=np.bool_), np.zeros(6))
