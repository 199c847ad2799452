"""Range sensing in three sectors (Definitions 4-5, Eqs. 20-22).

Readings are clearances (distance from the robot's body, not its centre) to the nearest
static and, separately, dynamic obstacle in the left, front and right sectors, capped at
the sensor range; plus the target's distance and bearing (theta) and the angle between
the robot's and the nearest mover's directions of motion (theta_d, Eq. 23).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from hcnm_lab.sensing.kernels import sector_disks, sector_segments

if TYPE_CHECKING:  # the engine imports sensing's kernels: sensing names its Scene only
    from hcnm_lab.engine.world import Scene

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
            ``course_horizon_s`` if both kept their heading and speed (the robot at its
            nominal speed), or None when no moving obstacle is in range. It feeds the
            ``subtasks.danger: course`` option.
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
        self._own_mover_bounds = m != s
        self._lo = np.ascontiguousarray(self.mover_bounds[:, 0])
        self._hi = np.ascontiguousarray(self.mover_bounds[:, 1])
        self._dyn_r = np.array([d.radius for d in scene.dynamic], dtype=float)
        self._dyn_v = np.array([d.speed for d in scene.dynamic], dtype=float)
        self._v = float(robot_speed)
        self._horizon = None if course_horizon_s is None else float(course_horizon_s)
        self._gx, self._gy = scene.goal
        self._s = np.empty(3)
        self._d = np.empty(3)

    def read(self, x: float, y: float, heading: float, dyn_xy: np.ndarray,
             dyn_heading: np.ndarray, dyn_moving: np.ndarray | None = None) -> Readings:
        """Readings at pose (x, y, heading) with movers at ``dyn_xy`` (m, 2)."""
        ang = self.bounds + heading
        cx, sx = np.cos(ang), np.sin(ang)
        reach = self.range + self.r
        rng, r = self.range, self.r
        segs = self.field.candidate_segments(x, y, reach)
        st, dy_ = self._s, self._d
        sector_segments(segs, x, y, cx, sx, reach, st)
        n_dyn = len(self._dyn_r)
        if n_dyn:
            if self._own_mover_bounds:
                mang = self.mover_bounds + heading
                cx, sx = np.cos(mang), np.sin(mang)
            sector_disks(dyn_xy[:, 0], dyn_xy[:, 1], self._dyn_r, x, y, heading, self._lo,
                         self._hi, cx, sx, dy_)
        else:
            dy_.fill(math.inf)
        static = (min(st[0] - r, rng), min(st[1] - r, rng), min(st[2] - r, rng))
        dyn = (min(dy_[0] - r, rng), min(dy_[1] - r, rng), min(dy_[2] - r, rng))
        dx, dy = self._gx - x, self._gy - y
        theta = wrap_angle(math.atan2(dy, dx) - heading)
        theta_d = cpa = None
        if n_dyn:
            clear = np.hypot(dyn_xy[:, 0] - x, dyn_xy[:, 1] - y) - self._dyn_r - r
            if dyn_moving is not None:
                clear = np.where(dyn_moving, clear, np.inf)
            k = int(np.argmin(clear))
            if clear[k] <= self.range:
                hk = float(dyn_heading[k])
                theta_d = wrap_angle(hk - heading)
                if self._horizon is not None:
                    cpa = self._cpa(
                        float(dyn_xy[k, 0]) - x, float(dyn_xy[k, 1]) - y,
                        self._dyn_v[k] * math.cos(hk) - self._v * math.cos(heading),
                        self._dyn_v[k] * math.sin(hk) - self._v * math.sin(heading),
                        float(self._dyn_r[k]))
        return Readings(static, dyn, math.hypot(dx, dy), theta, theta_d, cpa)

    def _cpa(self, px: float, py: float, wx: float, wy: float, r_m: float) -> float:
        """Least clearance over [0, horizon] of a mover at relative position (px, py)
        moving at relative velocity (wx, wy)."""
        ww = wx * wx + wy * wy
        t = 0.0 if ww <= 0.0 else min(max(-(px * wx + py * wy) / ww, 0.0), self._horizon)
        return math.hypot(px + wx * t, py + wy * t) - r_m - self.r
