"""Compiled kernels of the event engine: a whole behaviour of the disk robot in one call.

:func:`run_disk` plays the ticks of one behaviour exactly as the per-tick engine does
(:meth:`hcnm_lab.engine.sim.Engine._tick`): the disk's motion (:class:`DiskRobot.step`,
the same float operations in the same order), the static test, the mover test, arrival,
the time limit and the wait after a collision, and stops at the tick where the
behaviour ends. The engine then schedules one simpy event at that tick.

The static test must give what ``shapely.contains_xy(free, x, y)`` gives. :class:`Grid`
splits the free region's bounding box into square cells; a cell that no boundary edge
touches is wholly free or wholly blocked, and a point in a cell with edges is inside
when the cell's reference point is, flipped once per edge the segment between them
crosses. The crossing is decided from the signs of four orientations; where one of them
is too close to zero for its sign to be certain (the point within ``NEAR`` of an edge's
line, or a vertex within ``NEAR`` of the segment) the kernel stops *before* that tick
and the engine plays the tick in Python with shapely itself. So the answer is shapely's
own, and the Python path runs about once in 10^8 ticks.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from hcnm_lab.core.compiled import kernel

#: Distances (m) below which an orientation's sign is not trusted: the kernel defers.
NEAR = 1e-9
#: A cell's reference point keeps at least this distance (m) from its edges' lines.
REF_CLEAR = 1e-6
#: Side of a grid cell (m).
CELL = 0.25

INF = math.inf

# Kernel results (``code``).
RUNNING, DONE, ARRIVED, TIMED_OUT, STATIC, DYNAMIC, DEFER = 0, 1, 2, 3, 4, 5, 6

#: Remaining motion below this counts as done (:data:`hcnm_lab.engine.robots.EPS`).
EPS = 1e-9


class Grid:
    """The free region as cells for :func:`free_at` (see the module docstring).

    Attributes:
        x0, y0, h: Lower-left corner and cell side; nx, ny: cells per row and column.
        status: (nx * ny,) 1 where the cell (or its reference point) is free, else 0.
        start: (nx * ny + 1,) offsets into ``edges_of``: a cell's edges are
            ``edges_of[start[c]:start[c + 1]]``.
        edges_of: Edge indices per cell; edges: (E, 4) x1, y1, x2, y2; lens: (E,) lengths.
        ref: (nx * ny, 2) the cells' reference points.
    """

    def __init__(self, free: shapely.Geometry, cell: float = CELL):
        xmin, ymin, xmax, ymax = free.bounds if not free.is_empty else (0.0, 0.0, 1.0, 1.0)
        self.h = float(cell)
        self.x0, self.y0 = xmin - cell, ymin - cell
        self.nx = int(math.ceil((xmax - self.x0) / cell)) + 1
        self.ny = int(math.ceil((ymax - self.y0) / cell)) + 1
        self.edges = _boundary_edges(free)
        e = self.edges
        self.lens = np.hypot(e[:, 2] - e[:, 0], e[:, 3] - e[:, 1])
        lo_x = np.floor((np.minimum(e[:, 0], e[:, 2]) - self.x0) / cell - 1e-6).astype(np.int64)
        hi_x = np.floor((np.maximum(e[:, 0], e[:, 2]) - self.x0) / cell + 1e-6).astype(np.int64)
        lo_y = np.floor((np.minimum(e[:, 1], e[:, 3]) - self.y0) / cell - 1e-6).astype(np.int64)
        hi_y = np.floor((np.maximum(e[:, 1], e[:, 3]) - self.y0) / cell + 1e-6).astype(np.int64)
        self.start, self.edges_of = _bin_edges(lo_x, hi_x, lo_y, hi_y, self.nx, self.ny)
        self.ref = _references(self.x0, self.y0, self.h, self.nx, self.ny, self.start,
                               self.edges_of, e, self.lens, REFERENCE_POINTS, REF_CLEAR)
        if np.isnan(self.ref).any():  # pragma: no cover - five points all on edge lines
            raise RuntimeError("a grid cell has no reference point clear of its edges")
        self.status = shapely.contains_xy(free, self.ref[:, 0], self.ref[:, 1]).astype(np.int64)

    def packed(self) -> tuple[np.ndarray, np.ndarray]:
        """The grid in two flat arrays, as :func:`free_at` and :func:`run_disk` take it
        (every array argument of a compiled call costs some 45 ns to pass): integers
        ``nx, ny, E, status, start, edges_of`` and floats ``x0, y0, h, edges, lens,
        ref``."""
        ints = np.concatenate([[self.nx, self.ny, len(self.lens)], self.status, self.start,
                               self.edges_of]).astype(np.int64)
        floats = np.concatenate([[self.x0, self.y0, self.h], self.edges.ravel(), self.lens,
                                 self.ref.ravel()]).astype(float)
        return ints, floats


#: Where in a cell (fractions of its side) a reference point is tried, in order.
REFERENCE_POINTS = np.array([(0.5, 0.5), (0.3711, 0.6173), (0.6427, 0.2913),
                             (0.2137, 0.1979), (0.8123, 0.8531)])


@kernel()
def _bin_edges(lo_x, hi_x, lo_y, hi_y, nx, ny):  # pragma: no cover - compiled
    """Cell -> edges whose bounding box meets the cell, as CSR (start, indices)."""
    counts = np.zeros(nx * ny + 1, dtype=np.int64)
    for i in range(lo_x.shape[0]):
        for iy in range(max(lo_y[i], 0), min(hi_y[i], ny - 1) + 1):
            for ix in range(max(lo_x[i], 0), min(hi_x[i], nx - 1) + 1):
                counts[iy * nx + ix + 1] += 1
    start = np.cumsum(counts)
    fill = start[:-1].copy()
    idx = np.zeros(start[-1], dtype=np.int64)
    for i in range(lo_x.shape[0]):
        for iy in range(max(lo_y[i], 0), min(hi_y[i], ny - 1) + 1):
            for ix in range(max(lo_x[i], 0), min(hi_x[i], nx - 1) + 1):
                c = iy * nx + ix
                idx[fill[c]] = i
                fill[c] += 1
    return start, idx


@kernel()
def _references(x0, y0, h, nx, ny, start, edges_of, edges, lens, tries, clear):  # pragma: no cover
    """Per cell, the first of ``tries`` at least ``clear`` from its edges' lines (NaN if
    none is)."""
    ref = np.full((nx * ny, 2), np.nan)
    for c in range(nx * ny):
        bx = x0 + (c % nx) * h
        by = y0 + (c // nx) * h
        for t in range(tries.shape[0]):
            px = bx + tries[t, 0] * h
            py = by + tries[t, 1] * h
            ok = True
            for k in range(start[c], start[c + 1]):
                e = edges_of[k]
                o = ((edges[e, 2] - edges[e, 0]) * (py - edges[e, 1])
                     - (edges[e, 3] - edges[e, 1]) * (px - edges[e, 0]))
                if abs(o) <= clear * lens[e]:
                    ok = False
                    break
            if ok:
                ref[c, 0] = px
                ref[c, 1] = py
                break
    return ref


def _boundary_edges(geom: shapely.Geometry) -> np.ndarray:
    """Every ring edge of a (multi)polygon as an (E, 4) array."""
    rings = []
    for poly in shapely.get_parts(geom):
        if poly.is_empty:
            continue
        rings.append(np.asarray(poly.exterior.coords))
        rings += [np.asarray(r.coords) for r in poly.interiors]
    if not rings:
        return np.zeros((0, 4))
    return np.vstack([np.hstack([r[:-1], r[1:]]) for r in rings]).astype(float)


@kernel(nogil=True)
def free_at(px, py, gi, gf):  # pragma: no cover - compiled
    """1 when (px, py) lies in the free region's interior, 0 when not, -1 when unsure.

    The grid is :meth:`Grid.packed`'s two arrays, read in place: integers ``nx, ny, E``,
    then per cell its status, the cells' offsets into the edge lists (``nx * ny + 1``)
    and the edge lists; floats ``x0, y0, h``, then the edges (E, 4), their lengths and
    the cells' reference points (nx * ny, 2)."""
    nx, ny, ne = gi[0], gi[1], gi[2]
    x0, y0, h = gf[0], gf[1], gf[2]
    ix = int(math.floor((px - x0) / h))
    iy = int(math.floor((py - y0) / h))
    if ix < 0 or iy < 0 or ix >= nx or iy >= ny:
        return 0
    c = iy * nx + ix
    nc = nx * ny
    inside = gi[3 + c]
    a0, a1 = gi[3 + nc + c], gi[4 + nc + c]
    if a0 == a1:
        return inside
    of = 4 + 2 * nc  # the edge lists
    lens = 3 + 4 * ne  # the lengths; the reference points follow them
    cx = gf[lens + ne + 2 * c]
    cy = gf[lens + ne + 2 * c + 1]
    dx = px - cx
    dy = py - cy
    lcp = math.sqrt(dx * dx + dy * dy)
    for k in range(a0, a1):
        e = gi[of + k]
        ax = gf[3 + 4 * e]
        ay = gf[4 + 4 * e]
        bx = gf[5 + 4 * e]
        by = gf[6 + 4 * e]
        ex = bx - ax
        ey = by - ay
        o_p = ex * (py - ay) - ey * (px - ax)
        if abs(o_p) <= NEAR * gf[lens + e]:
            return -1
        o_c = ex * (cy - ay) - ey * (cx - ax)
        if (o_p > 0.0) == (o_c > 0.0):
            continue  # the point and the reference on one side of the edge's line
        o_a = dx * (ay - cy) - dy * (ax - cx)
        o_b = dx * (by - cy) - dy * (bx - cx)
        if abs(o_a) <= NEAR * lcp or abs(o_b) <= NEAR * lcp:
            return -1
        if (o_a > 0.0) != (o_b > 0.0):
            inside = 1 - inside
    return inside


@kernel(nogil=True)
def polygon_dist2(qx, qy, verts, a, b):  # pragma: no cover - compiled
    """Squared distance from (qx, qy) to the polygon ``verts[a:b]`` (a ring, its last
    vertex joined to its first), 0 inside it (crossing number)."""
    best = INF
    inside = False
    x1 = verts[b - 1, 0]
    y1 = verts[b - 1, 1]
    for k in range(a, b):
        x2 = verts[k, 0]
        y2 = verts[k, 1]
        ex = x2 - x1
        ey = y2 - y1
        wx = qx - x1
        wy = qy - y1
        ee = ex * ex + ey * ey
        u = 0.0 if ee <= 0.0 else min(max((wx * ex + wy * ey) / ee, 0.0), 1.0)
        px = wx - u * ex
        py = wy - u * ey
        d2 = px * px + py * py
        if d2 < best:
            best = d2
        if (y1 > qy) != (y2 > qy) and qx < x1 + (qy - y1) * ex / ey:
            inside = not inside
        x1 = x2
        y1 = y2
    return 0.0 if inside else best


@kernel(nogil=True)
def body_dist2(px, py, mx, my, heading, rotates, verts, a, b):  # pragma: no cover
    """Squared distance from (px, py) to a polygon body (``verts[a:b]`` in its own
    frame) whose reference point is at (mx, my), turned by ``heading`` if it rotates."""
    wx = px - mx
    wy = py - my
    if rotates:
        c = math.cos(heading)
        s = math.sin(heading)
        wx, wy = c * wx + s * wy, c * wy - s * wx
    return polygon_dist2(wx, wy, verts, a, b)


@kernel(nogil=True)
def near_mover(dyn, t, x, y, bodies, i0):  # pragma: no cover - compiled
    """The first mover from ``i0`` on whose bound a point (x, y) is inside at tick ``t``
    (-1: none): closer to its reference point than sqrt(bodies[i, 0]). ``dyn`` (ticks,
    m, 3) holds each mover's x, y and heading per tick; ``bodies`` (m, 4) its reach2, the
    first and the end row of its polygon in the vertices (equal: a disk) and 1.0 if the
    polygon turns with its heading. For a disk, reach2 is (radius + inflate)^2 and inside
    the bound is touching; for a polygon, (its extent + inflate)^2.

    Small enough for the compiler to fold into its caller: :func:`run_disk` tests it
    before it calls :func:`touching`, so a tick far from every mover makes no call (a
    call costs some 40 ns, about a tenth of a tick)."""
    for i in range(i0, dyn.shape[1]):
        dx = dyn[t, i, 0] - x
        dy = dyn[t, i, 1] - y
        if dx * dx + dy * dy < bodies[i, 0]:
            return i
    return -1


@kernel(nogil=True)
def touching(dyn, t, x, y, bodies, verts, inflate2):  # pragma: no cover - compiled
    """True when a robot disk centred at (x, y) touches a mover at tick ``t``: a disk
    when it is inside its bound (:func:`near_mover`), a polygon body (``verts`` rows of
    ``bodies[i, 1]`` to ``bodies[i, 2]``, in its own frame) when, inside its bound, the
    robot's centre is inside the polygon or closer to it than sqrt(inflate2). A scene of
    disks never reaches the polygon test."""
    i = near_mover(dyn, t, x, y, bodies, 0)
    while i >= 0:
        a = int(bodies[i, 1])
        b = int(bodies[i, 2])
        if a == b or body_dist2(x, y, dyn[t, i, 0], dyn[t, i, 1], dyn[t, i, 2],
                                bodies[i, 3] != 0.0, verts, a, b) < inflate2:
            return True
        i = near_mover(dyn, t, x, y, bodies, i + 1)
    return False


@kernel(nogil=True)
def _record(traj, n, t, x, y, hd, decision, flag):  # pragma: no cover - compiled
    """Write trajectory row ``n`` (tick, x, y, heading, decision, collision flag)."""
    traj[n, 0] = t
    traj[n, 1] = x
    traj[n, 2] = y
    traj[n, 3] = hd
    traj[n, 4] = decision
    traj[n, 5] = flag
    return n + 1


@kernel(nogil=True)
def run_disk(st, t, n, decision, traj, consts, dyn, bodies, verts, gi, gf):  # pragma: no cover
    """Play the disk's behaviour from tick ``t`` (the last tick played) on.

    ``st`` is a float array: x, y, heading, rem_turn, rem_adv, rem_wait, path length,
    ticks of the behaviour so far, waiting (0, or the collision's code while a mover still
    overlaps the restored robot), collisions, dynamic collisions, and the behaviour's
    start x, y; updated in place. Trajectory rows go to ``traj`` from row ``n`` when
    ``traj`` has rows, marked with ``decision``. ``consts`` holds what stays the same for
    the scene and robot (:data:`CONSTS`: the round's last tick, the turn and advance
    steps, the goal, its tolerance squared, the inflation squared, 1.0 for a recovery
    that waits while a mover overlaps, and where a collision leaves the robot: 0 the
    behaviour's start, 1 its last free pose, 2 where it touched); ``dyn``, ``bodies`` and ``verts`` are the movers as :func:`touching`
    takes them; ``gi`` and ``gf`` the free region (:meth:`Grid.packed`). Few arguments:
    each costs a call time. Returns (code, tick, rows, timed_out): the outcome
    (``DEFER``: tick ``tick + 1`` needs shapely, nothing of it was played).
    """
    limit, turn_step, adv_step = int(consts[0]), consts[1], consts[2]
    gx, gy, tol2, inflate2, wait_clear = consts[3], consts[4], consts[5], consts[6], consts[7]
    recover_to = consts[8]
    x, y, hd = st[0], st[1], st[2]
    rem_turn, rem_adv, rem_wait = st[3], st[4], int(st[5])
    path, ticks, waiting = st[6], int(st[7]), int(st[8])
    rec = traj.shape[0] > 0
    has_dyn = dyn.shape[1] > 0
    code = RUNNING
    timed_out = False
    while code == RUNNING:
        tn = t + 1
        if waiting:
            ticks += 1
            t = tn
            if rec:
                n = _record(traj, n, t, x, y, hd, decision, 1.0)
            if t >= limit:
                timed_out = True
            if timed_out or not (near_mover(dyn, t, x, y, bodies, 0) >= 0
                                 and touching(dyn, t, x, y, bodies, verts, inflate2)):
                code = waiting
                waiting = 0
            continue
        # the motion of one tick (DiskRobot.step)
        nx_, ny_, nh = x, y, hd
        n_turn, n_adv, n_wait = rem_turn, rem_adv, rem_wait
        moved = 0.0
        if n_turn > EPS or n_turn < -EPS:
            d = turn_step if n_turn > 0 else -turn_step
            if abs(d) >= abs(n_turn):
                d = n_turn
            nh += d
            n_turn -= d
            if abs(n_turn) <= EPS:
                n_turn = 0.0
        elif n_adv > EPS:
            d = adv_step if adv_step < n_adv else n_adv
            nx_ += d * math.cos(nh)
            ny_ += d * math.sin(nh)
            n_adv -= d
            moved = d
        elif n_wait > 0:
            n_wait -= 1
        free = free_at(nx_, ny_, gi, gf)
        if free < 0:
            code = DEFER
            break
        done = not (n_turn > EPS or n_turn < -EPS or n_adv > EPS or n_wait > 0)
        t = tn
        ticks += 1
        path += moved
        hit = 0
        if free == 0:
            hit = STATIC
        elif (has_dyn and near_mover(dyn, t, nx_, ny_, bodies, 0) >= 0
              and touching(dyn, t, nx_, ny_, bodies, verts, inflate2)):
            hit = DYNAMIC
        out_of_time = t >= limit
        if hit:
            st[9] += 1.0
            if hit == DYNAMIC:
                st[10] += 1.0
            # DiskRobot.recover, heading kept, motion cleared: back to the behaviour's
            # start (the engine keeps it in st[11], st[12]), or (recover_to 1) where it
            # was at the last free tick (x, y as they are), or (2) where it touched
            if recover_to == 0.0:
                x, y = st[11], st[12]
            elif recover_to == 2.0:
                x, y = nx_, ny_
            hd = nh
            rem_turn = rem_adv = 0.0
            rem_wait = 0
            if rec:
                n = _record(traj, n, t, x, y, hd, decision, 1.0)
            timed_out = out_of_time
            if (wait_clear != 0.0 and not out_of_time and has_dyn
                    and near_mover(dyn, t, x, y, bodies, 0) >= 0
                    and touching(dyn, t, x, y, bodies, verts, inflate2)):
                waiting = hit
                continue
            code = hit
            continue
        x, y, hd = nx_, ny_, nh
        rem_turn, rem_adv, rem_wait = n_turn, n_adv, n_wait
        if rec:
            n = _record(traj, n, t, x, y, hd, decision, 0.0)
        ex = x - gx
        ey = y - gy
        if ex * ex + ey * ey <= tol2:
            code = ARRIVED
        elif out_of_time:
            code = TIMED_OUT
            timed_out = True
        elif done:
            code = DONE
    st[0], st[1], st[2] = x, y, hd
    st[3], st[4], st[5] = rem_turn, rem_adv, rem_wait
    st[6], st[7], st[8] = path, ticks, float(waiting)
    return code, t, n, timed_out


#: What :func:`run_disk`'s ``consts`` holds, in order.
CONSTS = ("limit", "turn_step", "adv_step", "gx", "gy", "tol2", "inflate2", "wait_clear",
          "recover_to")


def no_movers(n_ticks: int = 1) -> tuple:
    """:func:`run_disk`'s ``dyn`` to ``inflate2`` for a scene without movers."""
    return np.zeros((n_ticks, 0, 3)), np.zeros((0, 4)), np.zeros((0, 2)), 0.0


def warm_up_cases():
    """:func:`run_disk`'s state and its arguments after the trajectory, for the warm-up
    calls: a small scene without movers, and one with a disk and a polygon mover (the
    sensing kernels' warm-up plays the same through its fused call)."""
    free = shapely.box(0.0, 0.0, 2.0, 2.0).difference(shapely.box(0.5, 0.5, 1.0, 1.0))
    gi, gf = Grid(free, cell=0.5).packed()
    square = np.array([[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]])
    dyn = np.zeros((12, 2, 3))
    dyn[:, :, :2] = 1.5
    movers = (dyn, np.array([[0.25, 0.0, 0.0, 1.0], [0.25, 0.0, 4.0, 1.0]]), square, 0.04)
    consts = np.array([10, 0.1, 0.05, 1.5, 1.5, 0.01, 0.04, 1.0, 0.0])
    for dyn, bodies, verts, _ in (no_movers(12), movers):
        st = np.zeros(13)
        st[0] = st[1] = st[11] = st[12] = 0.25
        st[4] = 0.05
        yield st, (consts, dyn, bodies, verts, gi, gf)


def warm_up() -> None:
    """Compile (or load from numba's cache) the engine's kernels once, outside any timed
    region (:func:`warm_up_cases`)."""
    for st, args in warm_up_cases():
        run_disk(st, 0, 0, 0, np.zeros((12, 6)), *args)
