"""Range sensing in three sectors (Definitions 4-5, Eqs. 20-22).

Readings are clearances (distance from the robot's body, not its centre) to the nearest
static and, separately, dynamic obstacle in the left, front and right sectors, capped at
the sensor range; plus the target's distance and bearing (theta) and the angle between
the robot's and the nearest mover's directions of motion (theta_d, Eq. 23). A mover's
clearance is from its body: a disk's centre distance less its radius, a polygon's
distance (its nearest point).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from hcnm_lab.engine.world import Scene
from hcnm_lab.sensing.kernels import read_sectors

TWO_PI = 2.0 * math.pi


def wrap_angle(a: float) -> float:
    """``a`` wrapped to (-pi, pi]."""
    a = math.fmod(a + math.pi, TWO_PI)
    if a <= 0.0:
        a += TWO_PI
    return a - math.pi


@dataclass(slots=True)
class Readings:
    """What the robot senses at one decision.

    Attributes:
        static: Clearance to static obstacles (left, front, right), metres.
        dynamic: Clearance to moving obstacles (left, front, right), metres.
        d_target: Distance from the robot's centre to the target.
        theta: Bearing of the target relative to the heading, radians in (-pi, pi].
        theta_d: Angle between the robot's and the nearest mover's directions of motion
            (radians), or None when no moving obstacle is in range.
        cpa: Least clearance (m) between the robot and that mover over the next
            ``course_horizon_s`` if both kept their velocity (the robot at its nominal
            speed along its heading, the mover at its speed now along its heading; a
            polygon body not turning), or None when no moving obstacle is in range. It
            feeds the ``subtasks.danger: course`` option.
    """

    static: tuple[float, float, float]
    dynamic: tuple[float, float, float]
    d_target: float
    theta: float
    theta_d: float | None
    cpa: float | None = None


class Sensor:
    """Three-sector range sensor over a prepared scene.

    Args:
        scene: The scene.
        body_radius: Robot radius (readings are clearances from the body).
        sensor_range: Maximum clearance reported; nothing in range reads as this.
        front_half_deg: Half-width of the front sector.
        side_deg: Outer edge of the side sectors.
        collision_inflate: Inflation of the field used for collisions (shares its cache).
        mover_side_deg: Outer edge of the side sectors for moving obstacles (default
            ``side_deg``); 180 makes the left and right sectors reach round to the back,
            so a mover behind the robot is sensed (an option; the paper's sectors end at
            90 degrees).
        robot_speed: The robot's nominal speed (m/s), for :attr:`Readings.cpa`.
        course_horizon_s: How far ahead :attr:`Readings.cpa` looks (s); None leaves
            ``cpa`` None (only ``subtasks.danger: course`` needs it).
    """

    def __init__(self, scene: Scene, body_radius: float, sensor_range: float = 2.0,
                 front_half_deg: float = 30.0, side_deg: float = 90.0,
                 collision_inflate: float | None = None,
                 mover_side_deg: float | None = None, robot_speed: float = 0.2,
                 course_horizon_s: float | None = 5.0):
        self.scene = scene
        self.r = float(body_radius)
        self.range = float(sensor_range)
        self.field = scene.field(collision_inflate if collision_inflate is not None
                                 else body_radius)
        f, s = math.radians(front_half_deg), math.radians(side_deg)
        # Sector bounds (start, end) counter-clockwise, relative to the heading.
        self.bounds = np.array([[f, s], [-f, f], [-s, -f]])  # left, front, right
        m = s if mover_side_deg is None else math.radians(mover_side_deg)
        self.mover_bounds = np.array([[f, m], [-f, f], [-m, -f]])
        own_mover_bounds = m != s
        # per mover its disk radius (-1: a polygon body, read from its edges) and body
        self._dyn_r = np.array([d.radius if d.body is None else -1.0 for d in scene.dynamic],
                               dtype=float)
        self._dyn_v = np.array([d.speed for d in scene.dynamic], dtype=float)
        spans, self._verts = scene.mover_bodies()
        self._bodies = np.column_stack([self._dyn_r, spans])
        self._v = float(robot_speed)
        self._horizon = None if course_horizon_s is None else float(course_horizon_s)
        self._gx, self._gy = scene.goal
        self._out = np.empty(10)
        #: where the reading at a behaviour's end goes (:meth:`fused_args`): its own,
        #: so that no other reading overwrites it before it is used
        self.after_out = np.empty(10)
        self._reach = self.range + self.r
        #: read_sectors' constants (laid out as kernels.REACH to kernels.HI say)
        self._consts = np.concatenate([
            [self._reach, self.range, self.r, self._gx, self._gy, float(own_mover_bounds)],
            self.bounds.ravel(), self.mover_bounds.ravel(), self.mover_bounds[:, 0],
            self.mover_bounds[:, 1]])
        self._all_moving = np.ones(len(scene.dynamic), dtype=np.bool_)
        #: every edge, when the field has no STRtree to narrow them (a small scene)
        self._segs = self.field.segments if self.field.tree is None else None

    def read(self, x: float, y: float, heading: float, dyn_xy: np.ndarray,
             dyn_heading: np.ndarray, dyn_moving: np.ndarray | None = None,
             dyn_speed: np.ndarray | None = None) -> Readings:
        """Readings at pose (x, y, heading) with movers at ``dyn_xy`` (m, 2), heading
        ``dyn_heading`` (m,) at speeds ``dyn_speed`` (m,; default: each mover's
        ``speed``), for :attr:`Readings.cpa`."""
        tracks = np.empty((1, len(dyn_heading), 3))
        tracks[0, :, :2] = dyn_xy
        tracks[0, :, 2] = dyn_heading
        return self.read_row(x, y, heading, 0, tracks, dyn_moving,
                             None if dyn_speed is None
                             else np.ascontiguousarray(dyn_speed, dtype=float)[None])

    def read_row(self, x: float, y: float, heading: float, t: int, tracks: np.ndarray,
                 dyn_moving: np.ndarray | None = None,
                 dyn_speed: np.ndarray | None = None) -> Readings:
        """:meth:`read` with the movers read from their tracks at row ``t``: x, y and
        heading as a (ticks, m, 3) array and speed as (ticks, m), as the engine keeps
        them (:attr:`hcnm_lab.engine.sim.Engine.tracks`, :meth:`~hcnm_lab.engine.sim.Engine.row`),
        so a decision neither slices nor copies them. The compiled kernel also gives
        theta and theta_d."""
        segs = self._segs
        if segs is None:
            segs = self.field.candidate_segments(x, y, self._reach)
        read_sectors(segs, x, y, heading, t, self._consts, tracks, self._bodies, self._verts,
                     self._all_moving if dyn_moving is None else dyn_moving, self._out)
        return self.readings(self._out.tolist(), x, y, heading, t, tracks, dyn_speed)

    def readings(self, out: list[float], x: float, y: float, heading: float, t: int,
                 tracks: np.ndarray, dyn_speed: np.ndarray | None = None) -> Readings:
        """The :class:`Readings` of a reading the kernel wrote (``out``: its output array
        as a list), at the pose and row of :meth:`read_row`'s arguments: :meth:`read_row`'s
        own, or :attr:`after_out`, the one made where a behaviour ended
        (:meth:`fused_args`)."""
        # with no movers the kernel writes the range; theta_d is NaN with none in range
        s_l, s_f, s_r, d_l, d_f, d_r, theta, theta_d, k, _ = out
        cpa = None
        if theta_d != theta_d:
            theta_d = None
        elif self._horizon is not None:
            k = int(k)
            hk = float(tracks[t, k, 2])
            v = self._dyn_v[k] if dyn_speed is None else float(dyn_speed[t, k])
            mx, my = float(tracks[t, k, 0]), float(tracks[t, k, 1])
            wx = v * math.cos(hk) - self._v * math.cos(heading)
            wy = v * math.sin(hk) - self._v * math.sin(heading)
            body = self.scene.dynamic[k]
            if body.body is None:
                cpa = self._cpa(mx - x, my - y, wx, wy, float(self._dyn_r[k]))
            else:
                cpa = self._cpa_body(body.body_at(mx, my, hk), x, y, wx, wy)
        return Readings((s_l, s_f, s_r), (d_l, d_f, d_r),
                        math.hypot(self._gx - x, self._gy - y), theta, theta_d, cpa)

    def fused_args(self, dyn_moving: np.ndarray, levels: np.ndarray) -> tuple | None:
        """What :func:`hcnm_lab.sensing.kernels.play_and_read` takes after the engine's
        kernel's arguments, for an engine whose movers move as ``dyn_moving`` says, the
        features graded by ``levels`` (:meth:`hcnm_lab.sensing.states.StateSpace.levels`;
        it writes :attr:`after_out`, the code last); None
        when this field narrows its edges by the robot's cell (an STRtree: the cell is
        known only once the behaviour has been played)."""
        if self._segs is None:
            return None
        return (self._segs, self._consts, self._bodies, dyn_moving, levels, self.after_out)

    def _cpa(self, px: float, py: float, wx: float, wy: float, r_m: float) -> float:
        """Least clearance over [0, horizon] of a mover at relative position (px, py)
        moving at relative velocity (wx, wy)."""
        ww = wx * wx + wy * wy
        t = 0.0 if ww <= 0.0 else min(max(-(px * wx + py * wy) / ww, 0.0), self._horizon)
        return math.hypot(px + wx * t, py + wy * t) - r_m - self.r

    def _cpa_body(self, body: shapely.Polygon, x: float, y: float, wx: float,
                  wy: float) -> float:
        """:meth:`_cpa` for a polygon body as it is now: the robot's centre moves from
        (x, y) at the velocity (-wx, -wy) relative to it; the least distance of that
        stretch of the horizon from the body, less the robot's radius."""
        h = self._horizon
        seen = shapely.LineString([(x, y), (x - wx * h, y - wy * h)]) if wx or wy \
            else shapely.Point(x, y)
        return float(shapely.distance(seen, body)) - self.r
