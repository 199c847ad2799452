"""Structured configs: the typed shape of every config group.

Hydra composes plain YAML from ``conf/``; :func:`hcnm_lab.config.settings_from` merges each
block into these dataclasses (wrong type, unknown key -> one-line error). A block that is a
:class:`Block` checks itself when it is built: its choices (``Annotated[str, Literal[...]]``)
and the ranges of its own values. What spans blocks, and the geometry, is
:mod:`hcnm_lab.validate`'s. Learners and robots add their own parameter dataclasses, built
on :class:`LearnerCfg` and :class:`RobotCfg`, through their registry entries.
"""

from __future__ import annotations

import functools
import typing
from dataclasses import dataclass, field
from typing import Annotated, Any, ClassVar, Literal

from hcnm_lab.errors import require, require_positive

#: OmegaConf's marker of a required value (``omegaconf.MISSING``), spelt out so the
#: schema does not import OmegaConf: a key left at it must be given.
MISSING: Any = "???"


@functools.cache
def choices(schema: type) -> dict[str, tuple[str, ...]]:
    """The choice fields of dataclass ``schema`` (``Annotated[str, Literal[...]]``) and
    their options."""
    try:
        hints = typing.get_type_hints(schema, include_extras=True)
    except (NameError, TypeError):  # a plugin's annotations that do not resolve here
        return {}
    found = {}
    for name, hint in hints.items():
        if typing.get_origin(hint) is Annotated:
            for meta in hint.__metadata__:
                if typing.get_origin(meta) is Literal:
                    found[name] = typing.get_args(meta)
    return found


def _one_of(options: tuple[str, ...]) -> str:
    quoted = [repr(o) for o in options]
    return quoted[0] if len(quoted) == 1 else f"{', '.join(quoted[:-1])} or {quoted[-1]}"


class Block:
    """A config block that checks itself when built (``__post_init__``): every choice
    field against its ``Literal`` options, then :meth:`check`. ``key`` names the block in
    the one-line errors (``sim.recovery: must be 'wait_clear' or 'restore'; got ...``)."""

    key: ClassVar[str] = ""

    def __post_init__(self) -> None:
        for name, options in choices(type(self)).items():
            value = getattr(self, name)
            require(f"{self.key}.{name}", value in options,
                    f"must be {_one_of(options)}; got {value!r}")
        self.check()

    def check(self) -> None:
        """The ranges of this block's own values (none unless a block says so)."""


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
class MoverBodyCfg:
    """A mover's body other than a disk, in the mover's own frame (x forward, y to its
    left, metres from its reference point, which follows the path): ``polygon``
    (vertices) or ``box`` (size, center, angle_deg); the keys of each are defined once in
    :data:`hcnm_lab.engine.world.BODY_SHAPES`. With ``rotate`` (the default) the body
    turns with the heading of the leg the mover is on; without, it keeps its axes."""

    shape: str = "polygon"
    vertices: list[Any] | None = None
    center: list[float] | None = None
    size: list[float] | None = None
    angle_deg: float = 0.0
    rotate: bool = True


@dataclass
class DynamicObstacleCfg:
    """A mover along ``path`` (waypoints), ``ping_pong`` or ``loop``: a disk of
    ``radius``, or a polygon ``body`` (one of the two).

    By default it starts at the first waypoint at t = 0 and moves at one ``speed``;
    ``speeds`` (one per segment), ``pauses`` (seconds at each waypoint), ``delay_s``,
    ``phase`` (fraction of its cycle) or ``start_point`` change its timing
    (:class:`hcnm_lab.engine.world.DynamicObstacle`).
    """

    path: list[Any] = field(default_factory=list)
    radius: float | None = None
    body: MoverBodyCfg | None = None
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
class SimCfg(Block):
    """The engine clock: ``dt`` seconds per tick, the round's time limit, how a
    collision is recovered (``wait_clear`` or the literal ``restore``), and which engine
    plays the ticks (``events``, or ``ticks``: the per-tick reference; the same run)."""

    key: ClassVar[str] = "sim"
    dt: float = 0.1
    round_time_limit_s: float = 300.0
    recovery: Annotated[str, Literal["wait_clear", "restore"]] = "wait_clear"
    engine: Annotated[str, Literal["events", "ticks"]] = "events"

    def check(self) -> None:
        """``dt`` and the round's limit are positive; the limit is at least one tick."""
        require_positive("sim.dt", self.dt)
        require_positive("sim.round_time_limit_s", self.round_time_limit_s)
        require("sim.round_time_limit_s", self.round_time_limit_s >= self.dt,
                "must be at least one tick (sim.dt)")


@dataclass
class OrientationCfg(Block):
    """Eq. 5's gain and the error weights (SPEC section 4)."""

    key: ClassVar[str] = "orientation"
    gamma: float = 0.5
    zeta: float = 1.5
    w_head: float = 0.3
    w_obs: float = 0.3
    w_danger: float = 0.5

    def check(self) -> None:
        """Eq. 5's gamma and zeta are positive, the weights at least zero."""
        require_positive("orientation.gamma", self.gamma)
        require_positive("orientation.zeta", self.zeta)
        for name in ("w_head", "w_obs", "w_danger"):
            v = getattr(self, name)
            require(f"orientation.{name}", v >= 0, f"must be >= 0; got {v}")


@dataclass
class SubtasksCfg(Block):
    """Sensing, discretization and sub-task selection (SPEC sections 2-3)."""

    key: ClassVar[str] = "subtasks"
    name: str = "signed"
    rules: str = "priority"
    theta: Annotated[str, Literal["signed", "binary"]] = "signed"
    theta_zero_deg: float = 10.0
    sensor_range: float = 2.0
    d_m: float = 0.9
    d_near_static: float | None = None
    d_near_dynamic: float | None = None
    target_near: float = 1.0
    theta_ds_deg: float = 60.0
    danger: Annotated[str, Literal["heading", "course"]] = "heading"
    course_clearance: float = 0.3
    course_horizon_s: float = 5.0
    front_half_deg: float = 30.0
    side_deg: float = 90.0
    mover_side_deg: float | None = None
    walls_are_obstacles: bool = True

    def check(self) -> None:
        """Distances positive and inside the sensor's range, sectors in order. Whether
        the thresholds clear the robot's ``d_s`` is :mod:`hcnm_lab.validate`'s."""
        for k in ("sensor_range", "d_m", "target_near", "front_half_deg", "side_deg"):
            require_positive(f"subtasks.{k}", getattr(self, k))
        for k in ("d_near_static", "d_near_dynamic"):
            if getattr(self, k) is not None:
                require_positive(f"subtasks.{k}", getattr(self, k))
        for k in ("d_m", "d_near_static", "d_near_dynamic"):
            v = getattr(self, k)
            # Nothing in range reads as the range, so every sector would read N.
            require(f"subtasks.{k}", v is None or v < self.sensor_range,
                    f"must be below subtasks.sensor_range ({self.sensor_range}); got {v}")
        require("subtasks.side_deg", self.front_half_deg < self.side_deg < 180,
                "must lie between front_half_deg and 180")
        require_positive("subtasks.course_horizon_s", self.course_horizon_s)
        require("subtasks.course_clearance", self.course_clearance >= 0,
                f"must be >= 0; got {self.course_clearance}")
        require("subtasks.mover_side_deg", self.mover_side_deg is None
                or self.front_half_deg < self.mover_side_deg <= 180,
                "must lie between front_half_deg and 180 (or be null: side_deg)")


@dataclass
class RobotCfg(Block):
    """The robot's body and motion. Robot plugins subclass this for their parameters,
    with their own ranges in :meth:`Block.check` and what needs the clock in
    :meth:`check_clock`; the shared body values are checked with the clock in
    :func:`hcnm_lab.validate.validate_common`."""

    key: ClassVar[str] = "robot"
    name: str = "disk"
    radius: float = 0.25
    speed: float = 0.2
    v_max: float = 0.15
    turn_rate_deg_s: float = 180.0
    d_s: float = 0.1

    def check_clock(self, dt: float) -> None:
        """What this robot needs of ``sim.dt`` (nothing, for the disk)."""


@dataclass
class LearnerCfg(Block):
    """What every learner's parameters hold: the keys the hierarchy builder and the warm
    start read (:func:`hcnm_lab.build.build_world`). Learner plugins subclass this for
    their own parameters and add range checks in :meth:`Block.check`.

    Attributes:
        name: The learner's registry name.
        structure: ``hierarchical`` (a tree per sub-task) or ``single`` (one tree).
        condition_on_state: Level-2 nodes keep a row per state (else one row).
        single_error: The single structure's error: ``all`` (every sub-task's terms) or
            ``dynamic`` (the dynamic-avoidance error alone).
        init_from: A saved learner state to start from (a warm start), or null.
    """

    key: ClassVar[str] = "learner"
    name: str = ""
    structure: Annotated[str, Literal["hierarchical", "single"]] = "hierarchical"
    condition_on_state: bool = True
    single_error: Annotated[str, Literal["all", "dynamic"]] = "all"
    init_from: str | None = None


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
