"""Checks that types cannot express: sizes, geometry and reachability of a config.

Every failure raises :class:`~hcnm_lab.errors.ConfigError` with the dotted key of the
offending value and a one-line message saying what would be right, so a user can fix the
YAML without reading a traceback.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from numbers import Real
from typing import Any

import numpy as np
import shapely
from shapely.validation import explain_validity

from hcnm_lab.engine.scenarios import build_scene
from hcnm_lab.engine.world import make_polygon
from hcnm_lab.errors import ConfigError, UnknownNameError
from hcnm_lab.planning import path_exists
from hcnm_lab.registry import SCENARIOS
from hcnm_lab.schema import EnvCfg

SHAPES = ("box", "circle", "polygon")
MODES = ("loop", "ping_pong")


def validate_common(
    dt: float, robot_radius: float, robot_speed: float, turn_rate: float, d_s: float, d_m: float
) -> None:
    """Check the clock, the robot's body and motion, and the distance thresholds.

    Args:
        dt: ``sim.dt``, seconds per tick.
        robot_radius: ``robot.radius`` in metres.
        robot_speed: ``robot.speed`` in metres per second.
        turn_rate: ``robot.turn_rate_deg_s`` in degrees per second.
        d_s: ``robot.d_s``, the minimum dangerous distance in metres.
        d_m: ``subtasks.d_m``, the maximum safe distance in metres.

    Raises:
        ConfigError: A value is not a positive number, or ``d_m <= d_s``.
    """
    _positive("sim.dt", dt, "seconds per tick, e.g. 0.1")
    _positive("robot.radius", robot_radius, "metres, e.g. 0.25")
    _positive("robot.speed", robot_speed, "metres per second, e.g. 0.2")
    _positive("robot.turn_rate_deg_s", turn_rate, "degrees per second, e.g. 180")
    _positive("robot.d_s", d_s, "metres, e.g. 0.1")
    _positive("subtasks.d_m", d_m, "metres, e.g. 0.9")
    if d_m <= d_s:
        raise ConfigError("subtasks.d_m", f"must be greater than robot.d_s ({d_s:g}); got {d_m:g}")


def validate_scene_config(
    env_cfg: EnvCfg, robot_radius: float, d_s: float, d_m: float, dt: float, key_prefix: str = "env"
) -> None:
    """Check an env config's sizes, shapes and placements, and that the goal is reachable.

    Args:
        env_cfg: The env block, already merged into :class:`EnvCfg`.
        robot_radius: Robot body radius in metres.
        d_s: Minimum dangerous distance; the centre must stay ``robot_radius + d_s`` from
            every obstacle and wall.
        d_m: Maximum safe distance (SPEC section 1). No scene check depends on it yet; it
            is taken so callers pass the whole distance context in one place.
        dt: Seconds per tick, to check that no mover jumps over the robot within a tick.
        key_prefix: The dotted key the env block sits at.

    Raises:
        ConfigError: The first problem found, keyed like ``env.obstacles[2].vertices``.
    """
    p = key_prefix
    inflate = robot_radius + d_s
    need = f"robot.radius + robot.d_s = {robot_radius:g} + {d_s:g} = {inflate:g} m"
    if env_cfg.kind not in SCENARIOS:
        raise ConfigError(f"{p}.kind", SCENARIOS.unknown_message(env_cfg.kind))
    w, h = _arena(f"{p}.arena", env_cfg.arena)
    arena = shapely.box(0.0, 0.0, w, h)
    _positive(f"{p}.goal_tolerance", env_cfg.goal_tolerance, "metres, e.g. 0.15")

    polys = [
        _obstacle(f"{p}.obstacles[{i}]", o, arena, w, h) for i, o in enumerate(env_cfg.obstacles)
    ]
    start = _point(f"{p}.start", env_cfg.start.x, env_cfg.start.y)
    goal = _point(f"{p}.goal", env_cfg.goal.x, env_cfg.goal.y)
    if not math.isfinite(env_cfg.start.heading_deg):
        raise ConfigError(f"{p}.start.heading_deg", "must be a finite number of degrees")
    for key, pt in ((f"{p}.start", start), (f"{p}.goal", goal)):
        _clear_of(key, pt, polys, env_cfg, w, h, inflate, need)

    for i, d in enumerate(env_cfg.dynamic_obstacles):
        _mover(f"{p}.dynamic_obstacles[{i}]", d, arena, start, inflate, dt)

    try:
        scene = build_scene(env_cfg)
    except UnknownNameError as err:  # the kind's builder chose an unknown name itself
        raise ConfigError(f"{p}.kind", str(err)) from None
    # Generated scenes (``random_field``) add movers the per-entry checks never saw.
    for k, mover in enumerate(scene.dynamic[len(env_cfg.dynamic_obstacles) :]):
        gap = shapely.Point(mover.waypoints[0]).distance(start)
        if gap < mover.radius + inflate:
            raise ConfigError(
                f"{p}.params",
                f"generated mover {k} starts {gap:.3g} m from the robot's start, less than "
                f"radius + r + d_s = {mover.radius + inflate:g} m; choose another seed",
            )
    if not path_exists(scene, inflate):
        raise ConfigError(
            p,
            f"no collision-free path from start to goal for a disk of radius r + d_s = "
            f"{robot_radius:g} + {d_s:g} = {inflate:g} m; widen a gap between obstacles "
            f"to more than {2 * inflate:g} m",
        )


# -- pieces ----------------------------------------------------------------------------
def _is_number(v: Any) -> bool:
    return isinstance(v, Real) and not isinstance(v, bool) and math.isfinite(float(v))


def _positive(key: str, value: Any, unit_hint: str) -> float:
    if not _is_number(value) or value <= 0:
        raise ConfigError(key, f"must be a positive number ({unit_hint}); got {value!r}")
    return float(value)


def _pair(key: str, v: Any, what: str = "[x, y]") -> tuple[float, float]:
    if (
        not isinstance(v, Sequence)
        or isinstance(v, str)
        or len(v) != 2
        or not all(_is_number(c) for c in v)
    ):
        raise ConfigError(key, f"must be a pair of numbers {what}; got {_show(v)}")
    return float(v[0]), float(v[1])


def _point(key: str, x: Any, y: Any) -> shapely.Point:
    return shapely.Point(_pair(key, [x, y]))


def _show(v: Any) -> str:
    """A short one-line rendering of a user value for a message."""
    text = " ".join(
        repr(list(v) if isinstance(v, Sequence) and not isinstance(v, str) else v).split()
    )
    return text if len(text) <= 80 else text[:77] + "..."


def _arena(key: str, arena: Any) -> tuple[float, float]:
    w, h = _pair(key, arena, "[width, height] in metres")
    if w <= 0 or h <= 0:
        raise ConfigError(key, f"width and height must be positive metres; got {_show(arena)}")
    return w, h


def _obstacle(key: str, o: Any, arena: shapely.Polygon, w: float, h: float) -> shapely.Polygon:
    """The polygon of one obstacle spec, after checking its fields."""
    if o.shape not in SHAPES:
        raise ConfigError(f"{key}.shape", f"unknown shape {o.shape!r}; known: {', '.join(SHAPES)}")
    if o.shape == "polygon":
        verts = o.vertices
        if not isinstance(verts, Sequence) or isinstance(verts, str) or len(verts) < 3:
            n = len(verts) if isinstance(verts, Sequence) else 0
            raise ConfigError(
                f"{key}.vertices", f"a polygon needs at least 3 [x, y] vertices; got {n}"
            )
        for j, v in enumerate(verts):
            _pair(f"{key}.vertices[{j}]", v)
        poly = make_polygon("polygon", vertices=verts)
        if not poly.is_valid or poly.area <= 0:
            why = explain_validity(poly) if not poly.is_valid else "zero area"
            raise ConfigError(
                f"{key}.vertices",
                f"not a valid polygon ({why}); list the vertices in order "
                "around the boundary, without crossings or repeats",
            )
    elif o.shape == "box":
        center = _pair(f"{key}.center", o.center)
        size = _pair(f"{key}.size", o.size, "[width, height] in metres")
        if size[0] <= 0 or size[1] <= 0:
            raise ConfigError(
                f"{key}.size", f"width and height must be positive metres; got {_show(o.size)}"
            )
        if not _is_number(o.angle_deg):
            raise ConfigError(
                f"{key}.angle_deg", f"must be a number of degrees; got {o.angle_deg!r}"
            )
        poly = make_polygon("box", center=center, size=size, angle_deg=o.angle_deg)
    else:
        center = _pair(f"{key}.center", o.center)
        radius = _positive(f"{key}.radius", o.radius, "metres")
        poly = make_polygon("circle", center=center, radius=radius)
    if not arena.covers(poly):
        x0, y0, x1, y1 = poly.bounds
        raise ConfigError(
            key,
            f"{_label(o)}lies partly outside the arena [0, {w:g}] x [0, {h:g}] (its bounds "
            f"are x {x0:.3g}..{x1:.3g}, y {y0:.3g}..{y1:.3g}); move or shrink it",
        )
    return poly


def _label(o: Any) -> str:
    return f"obstacle {o.name!r} " if getattr(o, "name", "") else ""


def _clear_of(
    key: str,
    pt: shapely.Point,
    polys: list[shapely.Polygon],
    env_cfg: EnvCfg,
    w: float,
    h: float,
    inflate: float,
    need: str,
) -> None:
    """Check that a disk centre at ``pt`` keeps ``inflate`` from walls and obstacles."""
    x, y = pt.x, pt.y
    walls = {"west": x, "south": y, "east": w - x, "north": h - y}
    side, dist = min(walls.items(), key=lambda kv: kv[1])
    if dist < 0:
        raise ConfigError(key, f"({x:g}, {y:g}) lies outside the arena [0, {w:g}] x [0, {h:g}]")
    if dist < inflate:
        raise ConfigError(
            key, f"({x:g}, {y:g}) is {dist:.3g} m from the {side} wall; it must be at least {need}"
        )
    for i, poly in enumerate(polys):
        name = env_cfg.obstacles[i].name
        where = f"{key.rsplit('.', 1)[0]}.obstacles[{i}]" + (f" ({name!r})" if name else "")
        if poly.covers(pt):
            raise ConfigError(key, f"({x:g}, {y:g}) lies inside {where}; move it into free space")
        dist = poly.distance(pt)
        if dist < inflate:
            raise ConfigError(
                key, f"({x:g}, {y:g}) is {dist:.3g} m from {where}; it must be at least {need}"
            )


def _mover(
    key: str, d: Any, arena: shapely.Polygon, start: shapely.Point, inflate: float, dt: float
) -> None:
    """Check one dynamic obstacle: path, radius, speed, mode and where it starts."""
    path = d.path
    if not isinstance(path, Sequence) or isinstance(path, str) or len(path) < 1:
        raise ConfigError(
            f"{key}.path",
            "needs at least one [x, y] waypoint (one waypoint: "
            f"it stands still); got {_show(path)}",
        )
    pts = np.array([_pair(f"{key}.path[{j}]", v) for j, v in enumerate(path)])
    radius = _positive(f"{key}.radius", d.radius, "metres, e.g. 0.25")
    speed = _positive(
        f"{key}.speed", d.speed, "metres per second, e.g. 0.2; a one-point path stands still"
    )
    if d.mode not in MODES:
        raise ConfigError(f"{key}.mode", f"unknown mode {d.mode!r}; known: {', '.join(MODES)}")
    line = shapely.Point(pts[0]) if len(pts) == 1 else shapely.LineString(pts)
    if not arena.covers(shapely.buffer(line, radius)):
        raise ConfigError(
            f"{key}.path",
            f"the disk (radius {radius:g} m) leaves the arena along "
            f"this path; keep it at least {radius:g} m inside the walls",
        )
    gap = shapely.Point(pts[0]).distance(start)
    if gap < radius + inflate:
        raise ConfigError(
            f"{key}.path",
            f"starts {gap:.3g} m from the robot's start; it must be "
            f"at least radius + r + d_s = {radius + inflate:g} m away",
        )
    # Collisions are checked once per tick: a mover stepping further than the reach
    # between the two centres could pass through the robot unseen.
    step = speed * dt
    if step >= radius + inflate:
        raise ConfigError(
            f"{key}.speed",
            f"moves {step:g} m per tick (dt = {dt:g} s), not less "
            f"than radius + r + d_s = {radius + inflate:g} m; "
            "lower it or sim.dt",
        )
