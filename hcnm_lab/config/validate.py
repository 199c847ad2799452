"""Checks that types cannot express: sizes, geometry and reachability of a config.

Every failure raises :class:`~hcnm_lab.core.errors.ConfigError` with the dotted key of the
offending value and a one-line message saying what would be right, so a user can fix the
YAML without reading a traceback.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from numbers import Real
from typing import Any

import numpy as np
import shapely
import shapely.ops
from shapely.validation import explain_validity

from hcnm_lab.core.errors import ConfigError, UnknownNameError, require, require_positive, shown
from hcnm_lab.core.registry import SCENARIOS
from hcnm_lab.core.schema import (
    EnvCfg,
    MoverBodyCfg,
    ObstacleCfg,
    RobotCfg,
    SimCfg,
    SubtasksCfg,
)
from hcnm_lab.engine.scenarios import build_scene, mover
from hcnm_lab.engine.world import (
    BODY_SHAPES,
    KEY_KINDS,
    SHAPES,
    START_POINT_TOL,
    DynamicObstacle,
    Scene,
    Shape,
)
from hcnm_lab.planning import GraphTooLargeError, path_exists, shortest_path

MODES = ("loop", "ping_pong")
#: A gap narrower than this many body radii reads as closed (no gap warning): the body
#: plainly does not fit, so nobody meant it as a way through.
CLOSED_BELOW = 1.0


def validate_blocks(sim: SimCfg, env: EnvCfg, sub: SubtasksCfg, robot: RobotCfg) -> None:
    """The checks across blocks, each block having checked its own values when built:
    the scene's own round limit against the clock, the sensing thresholds against the
    robot's ``d_s``, :func:`validate_common`, and the robot's own needs of the clock
    (:meth:`~hcnm_lab.core.schema.RobotCfg.check_clock`).

    Raises:
        ConfigError: The first problem found, keyed by the value to change.
    """
    if env.round_time_limit_s is not None:
        require_positive("env.round_time_limit_s", env.round_time_limit_s)
        require("env.round_time_limit_s", env.round_time_limit_s >= sim.dt,
                "must be at least one tick (sim.dt)")
    for k in ("d_near_static", "d_near_dynamic"):  # d_m: validate_common
        v = getattr(sub, k)
        require(f"subtasks.{k}", v is None or v > robot.d_s,
                f"must be greater than robot.d_s ({robot.d_s}); got {v}")
    if sub.static_levels == 3:  # VN, given or derived, must still read before a collision
        require("subtasks.d_very_near_static", sub.very_near_static > robot.d_s,
                f"must be greater than robot.d_s ({robot.d_s}); got {sub.very_near_static}")
    validate_common(sim.dt, robot.radius, robot.speed, robot.turn_rate_deg_s, robot.d_s,
                    sub.d_m)
    robot.check_clock(sim.dt)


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


@dataclass(frozen=True)
class SceneWarning:
    """Something in a scene that is allowed but likely unintended (one line)."""

    key: str
    message: str

    def __str__(self) -> str:
        return f"{self.key}: {self.message}"


def validate_scene_config(
    env_cfg: EnvCfg, robot_radius: float, d_s: float, d_m: float, dt: float, key_prefix: str = "env"
) -> list[SceneWarning]:
    """Check an env config's sizes, shapes and placements, its movers against the static
    geometry, the start and the goal, and that the goal is reachable.

    Args:
        env_cfg: The env block, already merged into :class:`EnvCfg`.
        robot_radius: Robot body radius in metres.
        d_s: Minimum dangerous distance; the centre must stay ``robot_radius + d_s`` from
            every obstacle and wall.
        d_m: Maximum safe distance (docs/model.md §1). No scene check depends on it yet; it
            is taken so callers pass the whole distance context in one place.
        dt: Seconds per tick, to check that no mover jumps over the robot within a tick.
        key_prefix: The dotted key the env block sits at.

    Returns:
        Warnings: gaps near the way to the goal too narrow for the body, movers whose
        sweep covers the goal or cuts every path (the robot must time its way past).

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

    warnings: list[SceneWarning] = []
    for i, d in enumerate(env_cfg.dynamic_obstacles):
        key = f"{p}.dynamic_obstacles[{i}]"
        warnings += _mover(key, d, arena, start, goal, polys, env_cfg, inflate, dt)

    try:
        scene = build_scene(env_cfg)
    except UnknownNameError as err:  # the kind's builder chose an unknown name itself
        raise ConfigError(f"{p}.kind", str(err)) from None
    # Generated scenes (``random_field``) add movers the per-entry checks never saw.
    for k, gen in enumerate(scene.dynamic[len(env_cfg.dynamic_obstacles) :]):
        if near := _too_near_start(gen, start, inflate):
            gap, pad = near
            raise ConfigError(f"{p}.params", f"generated mover {k} starts {gap:.3g} m from "
                              f"the robot's start, less than {_terms(pad)} = "
                              f"{pad + inflate:g} m; choose another seed")
    if not path_exists(scene, inflate):
        raise ConfigError(
            p,
            f"no collision-free path from start to goal for a disk of radius r + d_s = "
            f"{robot_radius:g} + {d_s:g} = {inflate:g} m; widen a gap between obstacles "
            f"to more than {2 * inflate:g} m",
        )
    movers = scene.dynamic[: len(env_cfg.dynamic_obstacles)]
    warnings += _movers_on_the_way(p, env_cfg, scene, movers, inflate)
    warnings += _narrow_gaps(p, env_cfg, scene, polys, robot_radius, d_s)
    return warnings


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
        raise ConfigError(key, f"must be a pair of numbers {what}; got {shown(v)}")
    return float(v[0]), float(v[1])


def _point(key: str, x: Any, y: Any) -> shapely.Point:
    return shapely.Point(_pair(key, [x, y]))


def _arena(key: str, arena: Any) -> tuple[float, float]:
    return _size(key, arena)


def _size(key: str, v: Any) -> tuple[float, float]:
    """``[width, height]``, both positive metres."""
    w, h = _pair(key, v, "[width, height] in metres")
    if w <= 0 or h <= 0:
        raise ConfigError(key, f"width and height must be positive metres; got {shown(v)}")
    return w, h


def _obstacle(key: str, o: Any, arena: shapely.Polygon, w: float, h: float) -> shapely.Polygon:
    """The polygon of one obstacle spec (:func:`_shape`), inside the arena."""
    poly = _shape(key, o, SHAPES, ObstacleCfg, "name")
    if not arena.covers(poly):
        x0, y0, x1, y1 = poly.bounds
        raise ConfigError(
            key,
            f"{_label(o)}lies partly outside the arena [0, {w:g}] x [0, {h:g}] (its bounds "
            f"are x {x0:.3g}..{x1:.3g}, y {y0:.3g}..{y1:.3g}); move or shrink it",
        )
    return poly


def _shape(key: str, o: Any, table: dict[str, Shape], schema: type, common: str
           ) -> shapely.Polygon:
    """The polygon of one shape spec ``o`` (an obstacle, or a mover's body), after
    checking its keys against its shape's definition in ``table``
    (:data:`hcnm_lab.engine.world.SHAPES` or ``BODY_SHAPES``); ``schema`` is the config
    dataclass of ``o`` and ``common`` the key every shape takes besides ``shape``."""
    spec = table.get(o.shape)
    if spec is None:
        raise ConfigError(f"{key}.shape",
                          f"unknown shape {o.shape!r}; known: {', '.join(sorted(table))}")
    _takes_only(key, o, spec, schema, common)
    required = {k: _kind(f"{key}.{k}", kind, getattr(o, k)) for k, kind in spec.keys.items()}
    given = {k: _kind(f"{key}.{k}", kind, getattr(o, k))
             for k, (kind, _) in spec.optional.items() if getattr(o, k) is not None}
    return _built(key, o.shape, spec, required, given)


def _takes_only(key: str, o: Any, spec: Shape, schema: type, common: str) -> None:
    """No field of ``schema`` set in ``o`` (not None, not its default) that its shape
    does not take."""
    takes = [*spec.keys, *spec.optional]
    for f in dataclasses.fields(schema):
        v = getattr(o, f.name)
        if f.name not in ("shape", common, *takes) and v is not None and v != f.default:
            raise ConfigError(f"{key}.{f.name}",
                              f"a {o.shape} takes no {f.name}; its keys: {', '.join(takes)}")


def _built(key: str, shape: str, spec: Shape, required: dict[str, Any],
           given: dict[str, Any]) -> shapely.Polygon:
    """The polygon ``spec`` builds from the checked keys, which must be valid with the
    ``required`` keys alone (else they are at fault) and with the optional ones
    ``given`` too (else the first of those is)."""
    for keys, blame in ((required, next(iter(spec.keys))),
                        ({**required, **given}, next(iter(given), None))):
        if blame is None:
            break
        poly = spec.build(**keys)
        if not isinstance(poly, shapely.Polygon) or not poly.is_valid or poly.area <= 0:
            why = "zero area" if poly.is_valid else explain_validity(poly)
            raise ConfigError(
                f"{key}.{blame}",
                f"not a valid {shape} ({why}); {spec.doc}, without crossings or repeats",
            )
    return poly


def _kind(key: str, kind: str, v: Any) -> Any:
    """``v`` checked as a value of a shape key kind (:data:`world.KEY_KINDS`)."""
    if v is None:
        raise ConfigError(key, f"missing; it must be {KEY_KINDS[kind]}")
    check = _KIND_CHECKS.get(kind)
    return check(key, v) if check else _points(key, kind, v)


def _metres(key: str, v: Any) -> float:
    """A positive number of metres."""
    return _positive(key, v, "metres")


def _degrees(key: str, v: Any) -> float:
    """A number of degrees."""
    if not _is_number(v):
        raise ConfigError(key, f"must be a number of degrees; got {v!r}")
    return float(v)


def _rings(key: str, v: Any) -> list[list[tuple[float, float]]]:
    """A list of rings (:func:`_points` each)."""
    if not _is_list(v):
        raise ConfigError(key, f"must be {KEY_KINDS['rings']}; got {shown(v)}")
    return [_kind(f"{key}[{j}]", "ring", r) for j, r in enumerate(v)]


def _points(key: str, kind: str, v: Any) -> list[tuple[float, float]]:
    """A list of [x, y]: at least 3 vertices for a ``ring``, 2 points for a ``line``."""
    least = 3 if kind == "ring" else 2
    if not _is_list(v) or len(v) < least:
        n = len(v) if _is_list(v) else 0
        what = "vertices" if kind == "ring" else "points"
        raise ConfigError(key, f"needs at least {least} [x, y] {what}; got {n}")
    return [_pair(f"{key}[{j}]", c) for j, c in enumerate(v)]


#: The check of each shape key kind (:data:`world.KEY_KINDS`) that is not a list of
#: points (:func:`_points`).
_KIND_CHECKS: dict[str, Callable[[str, Any], Any]] = {
    "point": _pair, "size": _size, "positive": _metres, "degrees": _degrees, "rings": _rings,
}


def _is_list(v: Any) -> bool:
    return isinstance(v, Sequence) and not isinstance(v, str)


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
    key: str,
    d: Any,
    arena: shapely.Polygon,
    start: shapely.Point,
    goal: shapely.Point,
    polys: list[shapely.Polygon],
    env_cfg: EnvCfg,
    inflate: float,
    dt: float,
) -> list[SceneWarning]:
    """Check one dynamic obstacle: path, body (radius or polygon), speeds, timing and
    mode; that its body keeps inside the arena and out of static obstacles, starts clear
    of the robot, and does not stand on the goal."""
    pts = _waypoints(key, d.path)
    _mover_body(key, d)
    _positive(
        f"{key}.speed", d.speed, "metres per second, e.g. 0.2; a one-point path stands still"
    )
    if d.mode not in MODES:
        raise ConfigError(f"{key}.mode", f"unknown mode {d.mode!r}; known: {', '.join(MODES)}")
    _mover_timing(key, d, len(pts))
    body = mover(d)
    _mover_start_point(key, d, body.route())
    label = f"mover {d.name!r}" if d.name else "the mover"
    core, pad = body.place()
    sweep = _area(core, pad)
    _sweep_in_arena(key, sweep, pad, arena)
    if near := _too_near_start(body, start, inflate):
        gap, pad0 = near
        raise ConfigError(f"{key}.path", f"{'starts' if pad0 else 'its body starts'} "
                          f"{gap:.3g} m from the robot's start; it must be at least "
                          f"{_terms(pad0)} = {pad0 + inflate:g} m away")
    # Collisions are checked once per tick: a mover stepping further than the reach
    # between the robot's centre and its body (a disk's: its centre) could pass unseen.
    step = body.max_speed * dt
    if step >= pad + inflate:
        raise ConfigError(
            f"{key}.speeds" if d.speeds is not None else f"{key}.speed",
            f"moves {step:g} m per tick (dt = {dt:g} s), not less "
            f"than {_terms(pad)} = {pad + inflate:g} m; "
            "lower it or sim.dt",
        )
    _sweep_clear_of(key, label, sweep, pad, polys, env_cfg)
    return _mover_and_goal(key, label, core, pad, len(pts) == 1, goal, inflate)


def _waypoints(key: str, path: Any) -> np.ndarray:
    """A mover's ``path``: at least one [x, y] waypoint, as an array."""
    if not _is_list(path) or len(path) < 1:
        raise ConfigError(
            f"{key}.path",
            "needs at least one [x, y] waypoint (one waypoint: "
            f"it stands still); got {shown(path)}",
        )
    return np.array([_pair(f"{key}.path[{j}]", v) for j, v in enumerate(path)])


def _sweep_in_arena(key: str, sweep: shapely.Geometry, pad: float,
                    arena: shapely.Polygon) -> None:
    """A mover's sweep (its place along the whole path) keeps inside the arena."""
    if not arena.covers(sweep):
        raise ConfigError(
            f"{key}.path",
            (f"the disk (radius {pad:g} m)" if pad else "its body")
            + " leaves the arena along this path; keep it "
            + (f"at least {pad:g} m inside the walls" if pad else "inside the walls"),
        )


def _sweep_clear_of(key: str, label: str, sweep: shapely.Geometry, pad: float,
                    polys: list[shapely.Polygon], env_cfg: EnvCfg) -> None:
    """A mover's sweep runs through no static obstacle."""
    for i, poly in enumerate(polys):
        overlap = shapely.intersection(sweep, poly)
        if overlap.area > 1e-9:
            c = overlap.representative_point()
            what = f"(radius {pad:g} m)" if pad else "(its body)"
            raise ConfigError(
                f"{key}.path",
                f"{label} {what} runs through {_obstacle_name(env_cfg, i)} at ({c.x:.3g}, "
                f"{c.y:.3g}); keep " + (f"its path at least {pad:g} m clear of it" if pad
                                        else "its body clear of it"),
            )


def _too_near_start(mover: Any, start: Any, inflate: float) -> tuple[float, float] | None:
    """(gap, pad) when ``mover`` starts closer to the robot's start (a point) than its
    pad (a disk's radius, 0 for a polygon body) plus ``inflate``; else None."""
    core, pad = mover.start_place()
    gap = core.distance(start)
    return (gap, pad) if gap < pad + inflate else None

def _terms(pad: float) -> str:
    """What the least distance from a mover's place is made of (:meth:`DynamicObstacle.
    place`): a disk's route keeps its radius + r + d_s, a polygon's body r + d_s."""
    return "radius + r + d_s" if pad else "r + d_s"


def _area(core: shapely.Geometry, pad: float, quad_segs: int = 8) -> shapely.Geometry:
    """A mover's place (:meth:`DynamicObstacle.place`) as one region."""
    return shapely.buffer(core, pad, quad_segs=quad_segs) if pad else core


def _mover_body(key: str, d: Any) -> None:
    """A mover's body: ``radius`` (a disk) or ``body`` (a polygon or box), not both."""
    if d.body is None:
        if d.radius is None:
            raise ConfigError(f"{key}.radius", "missing; a mover needs radius (a disk, in "
                              "metres, e.g. 0.25) or body (shape: polygon or box)")
        _positive(f"{key}.radius", d.radius, "metres, e.g. 0.25")
        return
    if d.radius is not None:
        raise ConfigError(f"{key}.body", f"a mover is a disk (radius) or a body, not both; "
                          f"got radius {d.radius!r} and a {d.body.shape} body")
    _shape(f"{key}.body", d.body, BODY_SHAPES, MoverBodyCfg, "rotate")


def _mover_and_goal(key: str, label: str, core: shapely.Geometry, pad: float, parked: bool,
                    goal: shapely.Point, inflate: float) -> list[SceneWarning]:
    """A parked mover must not stand on the goal; one passing over it is a warning."""
    reach = pad + inflate
    near_goal = core.distance(goal)
    if parked and near_goal < reach:
        raise ConfigError(
            f"{key}.path",
            f"{label} stands {near_goal:.3g} m from the goal ({goal.x:g}, {goal.y:g}), less "
            f"than {_terms(pad)} = {reach:g} m: the goal can never be reached",
        )
    if near_goal < reach:
        c = shapely.ops.nearest_points(core, goal)[0]
        return [SceneWarning(
            f"{key}.path",
            f"{label} passes {near_goal:.3g} m from the goal (at ({c.x:.3g}, {c.y:.3g})), less "
            f"than {_terms(pad)} = {reach:g} m: the goal is blocked while it passes",
        )]
    return []


def _mover_timing(key: str, d: Any, n_points: int) -> None:
    """A mover's timing keys: ``speeds`` (one per segment), ``pauses`` (one per
    waypoint), ``delay_s`` and ``phase``."""
    if d.speeds is not None:
        _speeds(key, d, n_points)
    if d.pauses is not None:
        _pauses(key, d.pauses, n_points)
    if not _is_number(d.delay_s) or d.delay_s < 0:
        raise ConfigError(f"{key}.delay_s", f"must be a number of seconds >= 0; got {d.delay_s!r}")
    if not _is_number(d.phase) or not 0 <= d.phase < 1:
        raise ConfigError(f"{key}.phase",
                          f"must be a fraction of the cycle in [0, 1); got {d.phase!r}")


def _speeds(key: str, d: Any, n_points: int) -> None:
    """A mover's ``speeds``: one positive speed per path segment (a loop's closing
    segment last)."""
    n_seg = n_points - 1 + (d.mode == "loop" and n_points > 1)
    _numbers(f"{key}.speeds", d.speeds, n_seg, "one speed per path segment"
             + (" (loop: the closing segment last)" if d.mode == "loop" else ""))
    for j, v in enumerate(d.speeds):
        _positive(f"{key}.speeds[{j}]", v, "metres per second")


def _pauses(key: str, pauses: Any, n_points: int) -> None:
    """A mover's ``pauses``: one pause of >= 0 seconds per waypoint."""
    _numbers(f"{key}.pauses", pauses, n_points, "one pause in seconds per waypoint")
    for j, v in enumerate(pauses):
        if v < 0:
            raise ConfigError(f"{key}.pauses[{j}]", f"must be >= 0 seconds; got {v!r}")


def _mover_start_point(key: str, d: Any, line: shapely.Geometry) -> None:
    """A mover's ``start_point``: on its path, and not given with ``phase``."""
    if d.start_point is None:
        return
    sp = _pair(f"{key}.start_point", d.start_point)
    if d.phase:
        raise ConfigError(f"{key}.start_point", "give phase or start_point, not both")
    off = line.distance(shapely.Point(sp))
    if off > START_POINT_TOL:
        raise ConfigError(f"{key}.start_point",
                          f"({sp[0]:g}, {sp[1]:g}) is {off:.3g} m off the path; it must "
                          f"lie on it (within {START_POINT_TOL:g} m)")


def _numbers(key: str, v: Any, n: int, what: str) -> None:
    if not _is_list(v) or not all(_is_number(x) for x in v):
        raise ConfigError(key, f"must be a list of numbers ({what}); got {shown(v)}")
    if len(v) != n:
        raise ConfigError(key, f"needs {n} values ({what}); got {len(v)}")


def _obstacle_name(env_cfg: EnvCfg, i: int) -> str:
    name = env_cfg.obstacles[i].name
    return f"obstacles[{i}]" + (f" ({name!r})" if name else "")


def _blocks(scene: Scene, extra: list[shapely.Geometry], inflate: float) -> bool:
    """Whether adding ``extra`` to the static obstacles cuts the start from the goal."""
    trial = Scene(scene.name, scene.width, scene.height, scene.start, scene.goal,
                  scene.goal_tolerance, [*scene.obstacles, *extra],
                  walls_are_obstacles=scene.walls_are_obstacles)
    return not path_exists(trial, inflate)


def _movers_on_the_way(
    p: str, env_cfg: EnvCfg, scene: Scene, movers: list[DynamicObstacle], inflate: float
) -> list[SceneWarning]:
    """Error for parked movers that cut the start from the goal for all time; warning
    for movers whose sweep cuts every path (passable only between their passes)."""
    _parked_out_of_the_way(p, env_cfg, scene, movers, inflate)
    return _sweeps_on_the_way(p, env_cfg, scene, movers, inflate)


def _cutting(scene: Scene, regions: dict[int, shapely.Geometry], inflate: float
             ) -> list[int]:
    """The movers of ``regions`` (which together cut the start from the goal) whose
    region alone cuts it, else all of them."""
    return [i for i in regions if _blocks(scene, [regions[i]], inflate)] or list(regions)


def _parked_out_of_the_way(p: str, env_cfg: EnvCfg, scene: Scene,
                           movers: list[DynamicObstacle], inflate: float) -> None:
    """The parked movers (one waypoint) do not cut the start from the goal."""
    parked = [i for i, m in enumerate(movers) if len(m.waypoints) == 1]
    bodies = {i: _area(*movers[i].place(), quad_segs=16) for i in parked}
    if parked and _blocks(scene, list(bodies.values()), inflate):
        alone = _cutting(scene, bodies, inflate)
        i = alone[0]
        names = ", ".join(_mover_name(env_cfg, k) for k in alone)
        x, y = movers[i].waypoints[0]
        raise ConfigError(
            f"{p}.dynamic_obstacles[{i}]",
            f"parked {names} at ({x:g}, {y:g}) cuts every path from start to goal for a disk "
            f"of radius r + d_s = {inflate:g} m; give it a path or move it",
        )


def _sweeps_on_the_way(p: str, env_cfg: EnvCfg, scene: Scene,
                       movers: list[DynamicObstacle], inflate: float) -> list[SceneWarning]:
    """A warning if the sweeps of the moving movers cut every path (passable only
    between their passes)."""
    ends = shapely.MultiPoint([scene.start[:2], scene.goal])
    places = {i: m.place() for i, m in enumerate(movers) if len(m.waypoints) > 1}
    # one sweeping start or goal cuts every path trivially: it has its own warning
    moving = [i for i, (core, pad) in places.items() if core.distance(ends) >= pad + inflate]
    if not moving:
        return []
    sweeps = {i: _area(*places[i]) for i in moving}
    if not _blocks(scene, list(sweeps.values()), inflate):
        return []
    alone = _cutting(scene, sweeps, inflate)
    names = ", ".join(_mover_name(env_cfg, k) for k in alone)
    return [SceneWarning(
        f"{p}.dynamic_obstacles[{alone[0]}]",
        f"every path from start to goal crosses the sweep of {names}: the robot can pass "
        "only between its passes",
    )]


def _way(scene: Scene, inflate: float) -> shapely.Geometry:
    """The way to the goal: the straight start-goal line and the shortest path (where
    the visibility graph is not too large), as one geometry."""
    way = [shapely.LineString([scene.start[:2], scene.goal])]
    try:
        path = shortest_path(scene, inflate)
    except GraphTooLargeError:
        path = None
    if path is not None and len(path) > 1:
        way.append(shapely.LineString(path))
    return shapely.union_all(way)


def _mover_name(env_cfg: EnvCfg, i: int) -> str:
    name = env_cfg.dynamic_obstacles[i].name
    return f"mover {name!r}" if name else f"mover {i}"


def _narrow_gaps(
    p: str, env_cfg: EnvCfg, scene: Scene, polys: list[shapely.Polygon], radius: float,
    d_s: float,
) -> list[SceneWarning]:
    """Warnings for gaps on or near the way to the goal that look open but are too narrow
    for the body plus d_s on both sides (the robot cannot pass; it may try).

    A gap is the least distance between two static obstacles, or an obstacle and a wall;
    it warns when it lies within ``2 * (radius + d_s)`` of the straight start-goal line or
    the shortest path, and is at least :data:`CLOSED_BELOW` body radii wide (narrower
    reads as closed) but narrower than ``2 * (radius + d_s)``.
    """
    inflate = radius + d_s
    width = 2 * inflate
    w, h = scene.width, scene.height
    walls = {"west wall": shapely.LineString([(0, 0), (0, h)]),
             "south wall": shapely.LineString([(0, 0), (w, 0)]),
             "east wall": shapely.LineString([(w, 0), (w, h)]),
             "north wall": shapely.LineString([(0, h), (w, h)])}
    parts = [(_obstacle_name(env_cfg, i), g) for i, g in enumerate(polys)]
    parts += list(walls.items())
    way = _way(scene, inflate)
    tree = shapely.STRtree([g for _, g in parts])
    out = []
    pairs = tree.query([g for _, g in parts], predicate="dwithin", distance=width)
    for a, b in zip(*pairs, strict=True):
        if a >= b or (a >= len(polys) and b >= len(polys)):
            continue
        (na, ga), (nb, gb) = parts[a], parts[b]
        gap = ga.distance(gb)
        if not CLOSED_BELOW * radius <= gap < width:
            continue
        pa, pb = shapely.ops.nearest_points(ga, gb)
        mid = shapely.LineString([pa, pb])
        if mid.distance(way) > width:
            continue
        c = mid.centroid
        out.append(SceneWarning(
            f"{p}.obstacles[{a}]",
            f"gap of {gap:.3g} m between {na} and {nb} at ({c.x:.3g}, {c.y:.3g}), near the "
            f"way to the goal, is narrower than 2 * (r + d_s) = {width:g} m: the body cannot "
            "pass; widen it or close it",
        ))
    return out
