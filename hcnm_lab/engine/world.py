"""Scene geometry: the arena, static obstacles as shapely polygons, moving obstacles.

Static geometry is prepared once per scene and per body radius (:meth:`Scene.field`):
the free region for a disk's centre, the obstacle edges as a numpy segment array for
sensing, and an STRtree over the edges for large scenes.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon

from hcnm_lab.engine.kernels import Grid

#: Segments above which sensing asks an STRtree for candidates instead of using all.
TREE_THRESHOLD = 256
#: Side (m) of the square cells whose sensing candidates an STRtree field keeps.
CANDIDATE_CELL = 0.5
#: Cells whose candidates are kept at most (then the cache starts again): memory bound.
CANDIDATE_CELLS = 4096
#: Circles become polygons with 4 * QUAD_SEGS vertices.
QUAD_SEGS = 16


@dataclass
class DynamicObstacle:
    """A body moving along waypoints: a disk, or a polygon.

    By default it starts at its first waypoint at t = 0 and moves at one uniform speed;
    the timing options change that (each defaults to today's behaviour).

    Its reference point follows the path (:meth:`track`). A disk is centred on it. A
    polygon body is given in the mover's own frame (x forward, y to its left, metres from
    the reference point); with ``rotate`` the frame turns with the heading of the leg the
    mover is on (at a waypoint it turns at once to the next leg's), without it the frame
    keeps the world's axes.

    Attributes:
        waypoints: (k, 2) array, k >= 2 (k == 1 or speed 0 means it stands still).
        radius: Disk radius in metres (0 for a polygon body).
        speed: Metres per second along the path (every segment without its own speed).
        mode: ``ping_pong`` (reverse at the ends) or ``loop`` (return to the first point).
        speeds: Metres per second per path segment (``loop``: the closing one last);
            a ping-pong mover comes back along a segment at the same speed.
        pauses: Seconds it waits each time it reaches each waypoint (one per waypoint).
        delay_s: Seconds it stands at its start position before it moves.
        phase: Where in its cycle it starts, as a fraction of the cycle time [0, 1).
        start_point: Where on its path it starts (the first pass; replaces ``phase``).
        body: (n, 2) polygon vertices in the mover's frame, or None for a disk of
            ``radius``.
        rotate: A polygon body turns with the mover's heading.
    """

    waypoints: np.ndarray
    radius: float
    speed: float
    mode: str = "ping_pong"
    name: str = ""
    speeds: tuple[float, ...] | None = None
    pauses: tuple[float, ...] | None = None
    delay_s: float = 0.0
    phase: float = 0.0
    start_point: tuple[float, float] | None = None
    body: np.ndarray | None = None
    rotate: bool = True

    @property
    def uniform(self) -> bool:
        """True when no timing option is set: the mover moves as it always has."""
        return (self.speeds is None and not any(self.pauses or ()) and self.delay_s == 0
                and self.phase == 0 and self.start_point is None)

    @property
    def max_speed(self) -> float:
        """The fastest it ever moves, in metres per second."""
        return max(self.speeds) if self.speeds else self.speed

    def track(self, n_ticks: int, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Positions (n_ticks + 1, 2) and headings (n_ticks + 1,) at ticks 0..n_ticks.

        Arc length at tick k is ``speed * k * dt`` (integer tick times: no drift). A
        mover with timing options follows its timetable (:meth:`timetable`) instead.
        """
        pos, heading, _ = self.motion(n_ticks, dt)
        return pos, heading

    def motion(self, n_ticks: int, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`track` and the speed (n_ticks + 1,) along the heading at each tick: 0
        while it waits (a delay, a pause, a parked mover), else its segment's speed
        (``speed`` itself for a mover without timing options)."""
        if not self.uniform:
            return self._timed_track(np.arange(n_ticks + 1) * dt)
        pts = np.asarray(self.waypoints, dtype=float)
        if self.mode == "loop" and len(pts) > 1:
            pts = np.vstack([pts, pts[:1]])
        seg = np.diff(pts, axis=0)
        lengths = np.hypot(seg[:, 0], seg[:, 1])
        total = float(lengths.sum())
        ticks = np.arange(n_ticks + 1)
        if total <= 0 or self.speed <= 0:
            pos = np.repeat(pts[:1], n_ticks + 1, axis=0)
            return pos, np.zeros(n_ticks + 1), np.zeros(n_ticks + 1)
        s = self.speed * ticks * dt
        direction = np.ones_like(s)
        if self.mode == "ping_pong":
            s = np.mod(s, 2 * total)
            back = s > total
            s = np.where(back, 2 * total - s, s)
            direction = np.where(back, -1.0, 1.0)
        else:
            s = np.mod(s, total)
        cum = np.concatenate([[0.0], np.cumsum(lengths)])
        idx = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(lengths) - 1)
        frac = (s - cum[idx]) / np.where(lengths[idx] > 0, lengths[idx], 1.0)
        pos = pts[idx] + seg[idx] * frac[:, None]
        heading = np.arctan2(seg[idx, 1] * direction, seg[idx, 0] * direction)
        return pos, heading, np.full(n_ticks + 1, float(self.speed))

    def timetable(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """One cycle as knots: times (n,), positions (n, 2), and the heading and speed
        held from each knot to the next (n,; the last knot's: its predecessor's heading,
        speed 0). Positions between knots are linear in time; a pause is two knots at one
        place (speed 0). The cycle starts at the first waypoint at time 0 and ends back
        there (ping-pong: after the way back) at ``times[-1]``."""
        pts = np.asarray(self.waypoints, dtype=float)
        n_seg = len(pts) - 1 + (self.mode == "loop" and len(pts) > 1)
        speeds = list(self.speeds) if self.speeds else [self.speed] * n_seg
        pauses = list(self.pauses) if self.pauses else [0.0] * len(pts)
        order = list(range(len(pts)))
        if self.mode == "loop":
            legs = [(i, (i + 1) % len(pts), i) for i in range(n_seg)]
        else:
            legs = [(i, i + 1, i) for i in order[:-1]]
            legs += [(i + 1, i, i) for i in reversed(order[:-1])]
        times, where, heads, moving = [0.0], [pts[0]], [], []
        for a, b, k in legs:
            d = pts[b] - pts[a]
            heads.append(math.atan2(d[1], d[0]))
            moving.append(float(speeds[k]))
            times.append(times[-1] + math.hypot(d[0], d[1]) / speeds[k])
            where.append(pts[b])
            if pauses[b] > 0:
                heads.append(heads[-1])
                moving.append(0.0)
                times.append(times[-1] + pauses[b])
                where.append(pts[b])
        heads.append(heads[-1] if heads else 0.0)
        moving.append(0.0)
        return np.array(times), np.array(where), np.array(heads), np.array(moving)

    def start_time(self) -> float:
        """The cycle time at which the mover starts (from ``phase`` or ``start_point``)."""
        times, where, _, _ = self.timetable()
        if self.start_point is None:
            return self.phase * times[-1]
        # the first knot interval whose segment passes through the start point
        p = np.asarray(self.start_point, dtype=float)
        for i in range(len(times) - 1):
            a, b = where[i], where[i + 1]
            d = b - a
            L2 = float(d @ d)
            u = 0.0 if L2 == 0 else float(np.clip((p - a) @ d / L2, 0.0, 1.0))
            if np.hypot(*(a + u * d - p)) <= START_POINT_TOL:
                return times[i] + u * (times[i + 1] - times[i])
        raise ValueError(f"start_point {tuple(p)} is not on the path")

    def _timed_track(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        times, where, heads, speeds = self.timetable()
        period = times[-1]
        if period <= 0:
            return np.repeat(where[:1], len(t), axis=0), np.zeros(len(t)), np.zeros(len(t))
        tau = np.mod(self.start_time() + np.maximum(t - self.delay_s, 0.0), period)
        pos = np.column_stack([np.interp(tau, times, where[:, 0]),
                               np.interp(tau, times, where[:, 1])])
        idx = np.clip(np.searchsorted(times, tau, side="right") - 1, 0, len(heads) - 1)
        return pos, heads[idx], np.where(t < self.delay_s, 0.0, speeds[idx])

    # -- the body ----------------------------------------------------------------------
    @property
    def extent(self) -> float:
        """How far its body reaches from its reference point (a disk: its radius)."""
        if self.body is None:
            return self.radius
        return float(np.hypot(self.body[:, 0], self.body[:, 1]).max())

    def outline_at(self, x: Any, y: Any, heading: Any) -> np.ndarray | None:
        """The polygon body's vertices in the world, its reference point at (x, y) and
        the mover heading ``heading``: (n, 2), or (k, n, 2) for arrays of k poses; None
        for a disk."""
        if self.body is None:
            return None
        x, y, h = (np.asarray(v, dtype=float)[..., None] for v in (x, y, heading))
        c, s = (np.cos(h), np.sin(h)) if self.rotate else (1.0, 0.0)
        bx, by = self.body[:, 0], self.body[:, 1]
        return np.stack([x + c * bx - s * by, y + s * bx + c * by], axis=-1)

    def body_at(self, x: float, y: float, heading: float) -> Polygon:
        """The body as a shapely polygon at one pose (a disk: a 4 * QUAD_SEGS-gon)."""
        outline = self.outline_at(x, y, heading)
        if outline is None:
            return shapely.Point(x, y).buffer(self.radius, quad_segs=QUAD_SEGS)
        return Polygon(outline)

    def start_pose(self) -> tuple[float, float, float]:
        """Where it is and its heading at t = 0."""
        pos, head = self.track(0, 1.0)
        return float(pos[0, 0]), float(pos[0, 1]), float(head[0])

    def route(self) -> shapely.Geometry:
        """The line its reference point travels (a point when parked; a loop: closed)."""
        pts = np.asarray(self.waypoints, dtype=float)
        if len(pts) == 1:
            return shapely.Point(pts[0])
        closed = self.mode == "loop" and len(pts) > 2
        return shapely.LineString(np.vstack([pts, pts[:1]]) if closed else pts)

    def place(self) -> tuple[shapely.Geometry, float]:
        """Everywhere its body goes, as a geometry and a padding: all points within the
        padding of the geometry, over a whole cycle. A disk: its route and its radius; a
        polygon: the union of its body swept along each leg of :meth:`timetable` (at
        that leg's heading) and 0."""
        if self.body is None:
            return self.route(), self.radius
        _, where, heads, _ = self.timetable()
        if len(where) == 1:
            return self.body_at(*where[0], heads[0]), 0.0
        parts = []
        for a, b, h in zip(where[:-1], where[1:], heads[:-1], strict=True):
            parts += _swept(self.outline_at(0.0, 0.0, h), a, b)
        return shapely.union_all(parts), 0.0

    def start_place(self) -> tuple[shapely.Geometry, float]:
        """Where its body is at t = 0, as :meth:`place` has it."""
        x, y, h = self.start_pose()
        if self.body is None:
            return shapely.Point(x, y), self.radius
        return self.body_at(x, y, h), 0.0


def _swept(outline: np.ndarray, a: np.ndarray, b: np.ndarray) -> list[Polygon]:
    """A polygon (vertices ``outline`` about the origin) translated from ``a`` to ``b``,
    as parts whose union is the swept region: the polygon at ``a`` and, for each edge,
    the parallelogram the edge sweeps (a point the polygon sweeps is in the polygon at
    ``a`` or on an edge's path)."""
    d = np.asarray(b, dtype=float) - np.asarray(a, dtype=float)
    parts = [Polygon(outline + a)]
    if not d.any():
        return parts
    ends = np.roll(outline, -1, axis=0)
    for p, q in zip(outline, ends, strict=True):
        e = q - p
        if abs(e[0] * d[1] - e[1] * d[0]) > 1e-12 * (np.hypot(*e) * np.hypot(*d)):
            parts.append(Polygon([p + a, q + a, q + b, p + b]))
    return parts


#: How far (metres) a mover's ``start_point`` may lie from its path.
START_POINT_TOL = 1e-3


@dataclass
class StaticField:
    """Static geometry prepared for one body radius.

    Attributes:
        inflate: The radius the obstacles are inflated by (body radius + d_s).
        free: The region where a disk centre is collision-free (prepared).
        segments: (n, 4) obstacle and wall edges x1, y1, x2, y2 (not inflated).
    """

    inflate: float
    free: shapely.Geometry
    segments: np.ndarray
    tree: shapely.STRtree | None
    _grid: Any = field(default=None, repr=False)
    _candidates: dict[tuple[int, int, float], np.ndarray] = field(default_factory=dict,
                                                                  repr=False)

    def collides(self, x: float, y: float) -> bool:
        """True when a disk centred at (x, y) is closer than allowed to anything static."""
        return not shapely.contains_xy(self.free, x, y)

    def grid(self) -> Grid:
        """The free region as cells for the event engine's kernel (built once)."""
        if self._grid is None:
            self._grid = Grid(self.free)
        return self._grid

    def candidate_segments(self, x: float, y: float, reach: float) -> np.ndarray:
        """Edges that may lie within ``reach`` of (x, y): with an STRtree, those whose
        bounding box meets the square ``reach`` round the point's cell of side
        :data:`CANDIDATE_CELL` (asked once per cell). That is a superset of the edges
        near the point, and the sector kernel skips an edge whose box is farther than
        ``reach`` itself, so the readings are the same as from the exact candidates or
        from every edge."""
        if self.tree is None:
            return self.segments
        c = CANDIDATE_CELL
        i, j = math.floor(x / c), math.floor(y / c)
        key = (i, j, reach)
        segs = self._candidates.get(key)
        if segs is None:
            if len(self._candidates) >= CANDIDATE_CELLS:
                self._candidates.clear()
            r = reach + 1e-6  # the cell's corner from floor(x / c) * c: a rounding's margin
            idx = self.tree.query(shapely.box(i * c - r, j * c - r, (i + 1) * c + r,
                                              (j + 1) * c + r))
            segs = self._candidates[key] = self.segments[idx]
        return segs


@dataclass
class Scene:
    """A scenario built from an ``env`` config.

    Attributes:
        width, height: Arena size in metres; the arena is [0, width] x [0, height].
        start: (x, y, heading in radians).
        goal: (x, y).
        obstacles: Static obstacles as shapely polygons.
        dynamic: Moving obstacles.
    """

    name: str
    width: float
    height: float
    start: tuple[float, float, float]
    goal: tuple[float, float]
    goal_tolerance: float
    obstacles: list[Polygon]
    dynamic: list[DynamicObstacle] = field(default_factory=list)
    walls_are_obstacles: bool = True
    _fields: dict[float, StaticField] = field(default_factory=dict, repr=False)

    @cached_property
    def arena(self) -> Polygon:
        """The arena rectangle."""
        return shapely.box(0.0, 0.0, self.width, self.height)

    @cached_property
    def obstacle_union(self) -> shapely.Geometry:
        """All static obstacles as one geometry."""
        return shapely.union_all(self.obstacles) if self.obstacles else Polygon()

    @cached_property
    def start_goal_distance(self) -> float:
        """Straight-line distance from start to goal (d_0 of the orientation error)."""
        return math.hypot(self.goal[0] - self.start[0], self.goal[1] - self.start[1])

    def free_region(self, inflate: float) -> shapely.Geometry:
        """Where a disk centre of radius ``inflate`` touches nothing static."""
        inner = shapely.box(inflate, inflate, self.width - inflate, self.height - inflate)
        if not self.obstacles:
            return inner
        grown = shapely.buffer(self.obstacle_union, inflate, quad_segs=QUAD_SEGS)
        return shapely.difference(inner, grown)

    def field(self, inflate: float) -> StaticField:
        """Prepared static geometry for bodies inflated by ``inflate`` (cached)."""
        key = round(float(inflate), 9)
        if key not in self._fields:
            free = self.free_region(inflate)
            shapely.prepare(free)
            segs = _edges(self.obstacles)
            if self.walls_are_obstacles:
                w, h = self.width, self.height
                walls = np.array(
                    [[0, 0, w, 0], [w, 0, w, h], [w, h, 0, h], [0, h, 0, 0]], dtype=float
                )
                segs = np.vstack([segs, walls]) if len(segs) else walls
            tree = None
            if len(segs) > TREE_THRESHOLD:
                tree = shapely.STRtree(shapely.linestrings(segs.reshape(-1, 2, 2)))
            self._fields[key] = StaticField(key, free, segs, tree)
        return self._fields[key]

    def dynamic_tracks(self, n_ticks: int, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Positions (n_ticks + 1, m, 2) and headings (n_ticks + 1, m) of the m movers."""
        pos, head, _ = self.dynamic_motion(n_ticks, dt)
        return pos, head

    def dynamic_motion(self, n_ticks: int, dt: float
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`dynamic_tracks` and the movers' speeds (n_ticks + 1, m)
        (:meth:`DynamicObstacle.motion`)."""
        m = len(self.dynamic)
        if not m:
            return np.zeros((n_ticks + 1, 0, 2)), *np.zeros((2, n_ticks + 1, 0))
        tracks = [d.motion(n_ticks, dt) for d in self.dynamic]
        return tuple(np.stack([t[k] for t in tracks], axis=1) for k in range(3))

    def mover_bodies(self) -> tuple[np.ndarray, np.ndarray]:
        """The movers' polygon bodies as the kernels take them: per mover (m, 3) the
        first and the end row of its vertices in ``vertices`` (equal for a disk: none)
        and 1.0 if it turns with its heading, and vertices (n, 2) in each mover's own
        frame."""
        bodies = [np.zeros((0, 2)) if d.body is None else np.asarray(d.body, dtype=float)
                  for d in self.dynamic]
        ends = np.cumsum([len(b) for b in bodies], dtype=float)
        spans = np.column_stack([ends - [len(b) for b in bodies], ends,
                                 [float(d.rotate) for d in self.dynamic]]).reshape(-1, 3)
        verts = np.ascontiguousarray(np.vstack([np.zeros((0, 2)), *bodies]))
        return spans, verts


def _edges(polys: list[Polygon]) -> np.ndarray:
    """All boundary edges of the polygons as an (n, 4) array."""
    rows = []
    for poly in polys:
        for ring in [poly.exterior, *poly.interiors]:
            c = np.asarray(ring.coords)
            rows.append(np.hstack([c[:-1], c[1:]]))
    return np.vstack(rows) if rows else np.zeros((0, 4))


@dataclass(frozen=True)
class Shape:
    """One obstacle shape: the keys it takes, what kind of value each is, and how they
    become a polygon. Geometry (:func:`make_polygon`), validation
    (:mod:`hcnm_lab.config.validate`) and the README read this one definition.

    Attributes:
        name: The ``shape:`` value.
        keys: Required keys and their kinds (see :data:`KEY_KINDS`).
        optional: Optional keys, their kinds and defaults: ``{key: (kind, default)}``.
        build: Builds the polygon from the keys (validated values).
        doc: One line for messages: what the shape is.
    """

    name: str
    keys: dict[str, str]
    optional: dict[str, tuple[str, Any]]
    build: Callable[..., Polygon]
    doc: str


#: What each key kind holds (the words validation uses in its messages).
KEY_KINDS = {
    "point": "[x, y]",
    "size": "[width, height] in positive metres",
    "positive": "a positive number of metres",
    "degrees": "a number of degrees",
    "ring": "a list of at least 3 [x, y] vertices",
    "rings": "a list of rings, each a list of at least 3 [x, y] vertices",
    "line": "a list of at least 2 [x, y] points",
}


def _polygon(vertices, holes=()) -> Polygon:
    shell = [tuple(map(float, v)) for v in vertices]
    if not holes:
        return Polygon(shell)
    return Polygon(shell, [[tuple(map(float, v)) for v in ring] for ring in holes])


def _box(center, size, angle_deg=0.0) -> Polygon:
    cx, cy = map(float, center)
    w, h = map(float, size)
    poly = shapely.box(cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2)
    if angle_deg:
        from shapely import affinity

        poly = affinity.rotate(poly, angle_deg, origin=(cx, cy))
    return poly


def _circle(center, radius) -> Polygon:
    return shapely.Point(*map(float, center)).buffer(float(radius), quad_segs=QUAD_SEGS)


def _wall(points, thickness) -> Polygon:
    # Square ends at the end points, mitred corners: an L of two walls meets cleanly.
    line = shapely.LineString([tuple(map(float, p)) for p in points])
    return line.buffer(float(thickness) / 2, cap_style="flat", join_style="mitre")


SHAPES: dict[str, Shape] = {s.name: s for s in (
    Shape("polygon", {"vertices": "ring"}, {"holes": ("rings", ())}, _polygon,
          "vertices in order round the boundary, optional holes"),
    Shape("box", {"center": "point", "size": "size"}, {"angle_deg": ("degrees", 0.0)}, _box,
          "a rectangle by centre and size, turned by angle_deg"),
    Shape("circle", {"center": "point", "radius": "positive"}, {}, _circle,
          "a disk by centre and radius"),
    Shape("wall", {"points": "line", "thickness": "positive"}, {}, _wall,
          "a polyline of the given thickness (square ends at its end points)"),
)}


def _body_box(size, center=(0.0, 0.0), angle_deg=0.0) -> Polygon:
    return _box(center, size, angle_deg)


#: The shapes a mover's body may take besides a disk (``radius``), in the mover's own
#: frame: x forward, y to its left, metres from its reference point.
BODY_SHAPES: dict[str, Shape] = {s.name: s for s in (
    Shape("polygon", {"vertices": "ring"}, {}, _polygon,
          "vertices in order round the body, in the mover's frame"),
    Shape("box", {"size": "size"},
          {"center": ("point", (0.0, 0.0)), "angle_deg": ("degrees", 0.0)}, _body_box,
          "a rectangle by size, centred on center (default: the reference point), turned "
          "by angle_deg"),
)}


def make_polygon(shape: str, **keys: Any) -> Polygon:
    """A shapely polygon for one obstacle spec (a :data:`SHAPES` name and its keys).

    Keys the shape does not take, and keys given as None, are ignored.

    Raises:
        ValueError: The shape is unknown or a required key is missing; the message
            names it.
    """
    return _build(SHAPES, shape, keys)


def make_body(shape: str, **keys: Any) -> np.ndarray:
    """A mover body's vertices (n, 2) in the mover's frame, for one ``body`` spec (a
    :data:`BODY_SHAPES` name and its keys), as :func:`make_polygon` builds obstacles."""
    return np.asarray(_build(BODY_SHAPES, shape, keys).exterior.coords, dtype=float)[:-1]


def _build(table: dict[str, Shape], shape: str, keys: dict[str, Any]) -> Polygon:
    spec = table.get(shape)
    if spec is None:
        raise ValueError(f"shape: unknown shape {shape!r}; known: {', '.join(sorted(table))}")
    args = {k: v for k, v in keys.items() if v is not None and (k in spec.keys or k in spec.optional)}
    missing = [k for k in spec.keys if k not in args]
    if missing:
        need = ", ".join(f"{k}: {KEY_KINDS[spec.keys[k]]}" for k in spec.keys)
        raise ValueError(f"{missing[0]}: a {shape} needs {need}")
    return spec.build(**args)
