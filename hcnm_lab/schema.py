"""Structured configs: the typed shape of every config group.

Hydra composes plain YAML from ``conf/``; :func:`hcnm_lab.config.settings_from` merges each
block into these dataclasses (wrong type, unknown key -> one-line error) and then checks
what types cannot (geometry, ranges). Learners and robots add their own parameter
dataclasses through their registry entries.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

#: OmegaConf's marker of a required value (``omegaconf.MISSING``), spelt out so the
#: schema imports nothing: a key left at it must be given.
MISSING: Any = "???"


@dataclass
class PoseCfg:
    """A pose: position in metres (required), heading in degrees (counter-clockwise
    from +x)."""

    x: float = MISSING
    y: float = MISSING
    heading_deg: float = 0.0


@dataclass
class PointCfg:
    """A point in metres (both coordinates required)."""

    x: float = MISSING
    y: float = MISSING


@dataclass
class ObstacleCfg:
    """A static obstacle: ``polygon`` (vertices, optional holes), ``box`` (center, size,
    angle), ``circle`` (center, radius) or ``wall`` (points, thickness); the keys of
    each are defined once in :data:`hcnm_lab.engine.world.SHAPES`."""

    shape: str = "polygon"
    vertices: list[Any] | None = None
    holes: list[Any] | None = None
    center: list[float] | None = None
    size: list[float] | None = None
    angle_deg: float = 0.0
    radius: float | None = None
    points: list[Any] | None = None
    thickness: float | None = None
    name: str = ""


@dataclass
class DynamicObstacleCfg:
    """A disk moving along ``path`` (waypoints), ``ping_pong`` or ``loop``.

    By default it starts at the first waypoint at t = 0 and moves at one ``speed``;
    ``speeds`` (one per segment), ``pauses`` (seconds at each waypoint), ``delay_s``,
    ``phase`` (fraction of its cycle) or ``start_point`` change its timing
    (:class:`hcnm_lab.engine.world.DynamicObstacle`).
    """

    path: list[Any] = field(default_factory=list)
    radius: float = 0.25
    speed: float = 0.2
    mode: str = "ping_pong"
    name: str = ""
    speeds: list[float] | None = None
    pauses: list[float] | None = None
    delay_s: float = 0.0
    phase: float = 0.0
    start_point: list[float] | None = None


@dataclass
class EnvCfg:
    """A scenario: arena, start and goal (required), static and dynamic obstacles, and
    the scene's own defaults (``round_time_limit_s``: null keeps ``sim``'s).

    ``file`` asks for the scene to be read from a YAML file (``env.file=path``);
    :mod:`hcnm_lab.scene_file` does so and records the path in ``source``.
    """

    name: str = "custom"
    kind: str = "literal"
    description: str = ""
    arena: list[float] = MISSING
    start: PoseCfg = MISSING
    goal: PointCfg = MISSING
    goal_tolerance: float = 0.15
    round_time_limit_s: float | None = None
    obstacles: list[ObstacleCfg] = field(default_factory=list)
    dynamic_obstacles: list[DynamicObstacleCfg] = field(default_factory=list)
    params: dict[str, Any] = field(default_factory=dict)
    file: str | None = None
    source: str = ""


@dataclass
class SimCfg:
    """The engine clock: ``dt`` seconds per tick, the round's time limit, how a
    collision is recovered (``wait_clear`` or the literal ``restore``), and which engine
    plays the ticks (``events``, or ``ticks``: the per-tick reference; the same run)."""

    dt: float = 0.1
    round_time_limit_s: float = 300.0
    recovery: str = "wait_clear"
    engine: str = "events"


@dataclass
class SubtasksCfg:
    """Sensing, discretization and sub-task selection (SPEC sections 2-3)."""

    name: str = "signed"
    rules: str = "priority"
    theta: str = "signed"
    theta_zero_deg: float = 10.0
    sensor_range: float = 2.0
    d_m: float = 0.9
    d_near_static: float | None = None
    d_near_dynamic: float | None = None
    target_near: float = 1.0
    theta_ds_deg: float = 60.0
    danger: str = "heading"
    course_clearance: float = 0.3
    course_horizon_s: float = 5.0
    front_half_deg: float = 30.0
    side_deg: float = 90.0
    mover_side_deg: float | None = None
    walls_are_obstacles: bool = True


@dataclass
class RobotCfg:
    """The robot's body and motion. Robot plugins subclass this for their parameters."""

    name: str = "disk"
    radius: float = 0.25
    speed: float = 0.2
    v_max: float = 0.15
    turn_rate_deg_s: float = 180.0
    d_s: float = 0.1


@dataclass
class TrackingCfg:
    """Where records go: ``mlflow`` (default), ``console`` or ``none``."""

    name: str = "mlflow"
    uri: str | None = None
    experiment: str | None = None
    artifacts: bool = True
    figures: bool = True
    progress: bool | None = None
    background: bool = True


@dataclass
class ExperimentCfg:
    """An experiment preset: a name, and for ``transfer`` the phases it runs: ``phases``,
    or ``arms`` (name -> phases) of which a job runs the one named ``arm``."""

    name: str | None = None
    phases: list[dict[str, Any]] = field(default_factory=list)
    arms: dict[str, Any] = field(default_factory=dict)
    arm: str | None = None
