"""Structured configs: the typed shape of every config group.

Hydra composes plain YAML from ``conf/``; :func:`hcnm_lab.config.settings.settings_from` merges each
block into these dataclasses (wrong type, unknown key -> one-line error). A block that is a
:class:`Block` checks itself when it is built: its choices (``Annotated[str, Literal[...]]``)
and the bounds declared on its numbers (``Annotated[float, Gt(0)]``, with
:mod:`annotated_types`), each written once on its field. What spans blocks, and the geometry, is
:mod:`hcnm_lab.config.validate`'s. Learners and robots add their own parameter dataclasses, built
on :class:`LearnerCfg` and :class:`RobotCfg`, through their registry entries.
"""

from __future__ import annotations

import functools
import math
import typing
from dataclasses import dataclass, field
from typing import Annotated, Any, ClassVar, Literal

from annotated_types import BaseMetadata, Ge, GroupedMetadata, Gt, Interval, Le, Lt, Predicate

from hcnm_lab.core.errors import require

#: OmegaConf's marker of a required value (``omegaconf.MISSING``), spelt out so the
#: schema does not import OmegaConf: a key left at it must be given.
MISSING: Any = "???"


@functools.cache
def _hints(schema: type) -> dict[str, Any]:
    try:
        return typing.get_type_hints(schema, include_extras=True)
    except (NameError, TypeError):  # a plugin's annotations that do not resolve here
        return {}


def _metadata(hint: Any) -> tuple[Any, ...]:
    return hint.__metadata__ if typing.get_origin(hint) is Annotated else ()


@functools.cache
def choices(schema: type) -> dict[str, tuple[str, ...]]:
    """The choice fields of dataclass ``schema`` (``Annotated[str, Literal[...]]``) and
    their options."""
    return {name: typing.get_args(meta) for name, hint in _hints(schema).items()
            for meta in _metadata(hint) if typing.get_origin(meta) is Literal}


@functools.cache
def bounds(schema: type) -> dict[str, tuple[BaseMetadata, ...]]:
    """The numeric fields of dataclass ``schema`` with declared bounds
    (``Annotated[float, Gt(0)]``, ``Interval(gt=0, le=1)``, ``IsFinite``: the
    :mod:`annotated_types` constraints) and their constraints, an ``Interval`` split into
    its ends."""
    found = {}
    for name, hint in _hints(schema).items():
        rules = []
        for meta in _metadata(hint):
            parts = list(meta) if isinstance(meta, GroupedMetadata) else [meta]
            rules += [m for m in parts if isinstance(m, Gt | Ge | Lt | Le | Predicate)]
        if rules:
            found[name] = tuple(rules)
    return found


def _in_bounds(value: Any, rules: tuple[BaseMetadata, ...]) -> bool:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        return False
    for r in rules:
        ok = (value > r.gt if isinstance(r, Gt) else value >= r.ge if isinstance(r, Ge)
              else value < r.lt if isinstance(r, Lt) else value <= r.le if isinstance(r, Le)
              else r.func(value))
        if not ok:
            return False
    return True


#: The constraints that make each end of a bound, the strict one first: (type, its
#: attribute, the bracket it is written with).
_LOWER_ENDS = ((Gt, "gt", "("), (Ge, "ge", "["))
_UPPER_ENDS = ((Lt, "lt", ")"), (Le, "le", "]"))
#: The comparison a bound with one end is written with, by its bracket.
_SIGNS = {"(": ">", "[": ">=", ")": "<", "]": "<="}


def _end(rules: tuple[BaseMetadata, ...], ends: tuple[tuple[type, str, str], ...]
         ) -> tuple[str, str] | None:
    """(value, bracket) of the first of ``rules`` of the first kind of ``ends`` that has
    one (:data:`_LOWER_ENDS`, :data:`_UPPER_ENDS`), or None."""
    for kind, attr, bracket in ends:
        for r in rules:
            if isinstance(r, kind):
                return f"{getattr(r, attr):g}", bracket
    return None


def _bounds_text(rules: tuple[BaseMetadata, ...]) -> str:
    """``a positive number``, ``a number >= 1``, ``a number in (0, 1]``, ``a finite
    number``: what the one-line error says a value must be."""
    lo, hi = _end(rules, _LOWER_ENDS), _end(rules, _UPPER_ENDS)
    if lo and hi:
        return f"a number in {lo[1]}{lo[0]}, {hi[0]}{hi[1]}"
    if lo == ("0", "("):
        return "a positive number"
    if lo or hi:
        v, b = lo or hi
        return f"a number {_SIGNS[b]} {v}"
    return "a finite number"


def _one_of(options: tuple[str, ...]) -> str:
    quoted = [repr(o) for o in options]
    return quoted[0] if len(quoted) == 1 else f"{', '.join(quoted[:-1])} or {quoted[-1]}"


class Block:
    """A config block that checks itself when built (``__post_init__``): every choice
    field against its ``Literal`` options, every bounded number against its declared
    bounds (finite, and within them; None passes where a field may be None), then
    :meth:`check` for what relates one field to another. ``key`` names the block in the
    one-line errors (``sim.recovery: must be one of 'wait_clear', ...; got ...``,
    ``learner.cooling: must be a number in (0, 1]; got 2.0``)."""

    key: ClassVar[str] = ""

    def __post_init__(self) -> None:
        for name, options in choices(type(self)).items():
            value = getattr(self, name)
            require(f"{self.key}.{name}", value in options,
                    f"must be {_one_of(options)}; got {value!r}")
        for name, rules in bounds(type(self)).items():
            value = getattr(self, name)
            require(f"{self.key}.{name}", value is None or _in_bounds(value, rules),
                    f"must be {_bounds_text(rules)}; got {value!r}")
        self.check()

    def check(self) -> None:
        """What relates this block's values to each other (nothing unless a block says
        so); each value's own bounds are declared on its field."""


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
class RandomFieldCfg(Block):
    """``env.params`` of a ``random_field`` scene (``conf/env/scaled.yaml``): how many
    random boxes and circles (``n_static``) and movers (``n_dynamic``) of about ``size``
    metres are scattered, none within ``keep_clear`` metres of the start or the goal, from
    ``seed``. Bounded: a scene someone hands the program cannot ask for millions."""

    key: ClassVar[str] = "env.params"
    seed: Annotated[int, Ge(0)] = 0
    n_static: Annotated[int, Ge(0), Le(100_000)] = 1000
    n_dynamic: Annotated[int, Ge(0), Le(1_000)] = 20
    size: Annotated[float, Gt(0), Le(1_000)] = 0.3
    keep_clear: Annotated[float, Ge(0), Le(1_000)] = 1.0


@dataclass
class EnvCfg:
    """A scenario: arena, start and goal (required), static and dynamic obstacles, and
    the scene's own defaults (``round_time_limit_s``: null keeps ``sim``'s).

    ``scale`` multiplies every length of a ``literal`` scene (arena, poses, obstacles,
    movers' paths and bodies) and nothing else: the robot, its speed, Table I, movers'
    speeds and every time stay as they are (docs/choices.md: the paper gives no scene
    dimensions; ``env.scale=0.5`` is the half-size reading).

    ``file`` asks for the scene to be read from a YAML file (``env.file=path``);
    :mod:`hcnm_lab.config.scene_file` does so and records the path in ``source``.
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
    scale: float = 1.0
    file: str | None = None
    source: str = ""


@dataclass
class SimCfg(Block):
    """The engine clock: ``dt`` seconds per tick, the round's time limit, how a
    collision is recovered (``wait_clear`` or the literal ``restore``), and which engine
    plays the ticks (``events``, or ``ticks``: the per-tick reference; the same run).
    Their defaults are written once, in conf/config.yaml's ``sim`` block: here a key
    missing from it is an error."""

    key: ClassVar[str] = "sim"
    dt: Annotated[float, Gt(0)]
    round_time_limit_s: Annotated[float, Gt(0)]
    recovery: Annotated[str, Literal["wait_clear", "restore", "stop", "end"]]
    engine: Annotated[str, Literal["events", "ticks"]]

    def check(self) -> None:
        """The round's limit is at least one tick."""
        require("sim.round_time_limit_s", self.round_time_limit_s >= self.dt,
                "must be at least one tick (sim.dt)")


@dataclass
class OrientationCfg(Block):
    """Eq. 5's gain and the error weights (docs/model.md §4). Their values are written
    once, in conf/orientation/eq5.yaml: here a key missing from it is an error."""

    key: ClassVar[str] = "orientation"
    gamma: Annotated[float, Gt(0)]
    zeta: Annotated[float, Gt(0)]
    w_head: Annotated[float, Ge(0)]
    w_obs: Annotated[float, Ge(0)]
    w_danger: Annotated[float, Ge(0)]


@dataclass
class SubtasksCfg(Block):
    """Sensing, discretization and sub-task selection (docs/model.md §2-3). Their values
    are written once, in each conf/subtasks/ file: here a key missing from it is an error.
    ``d_near_static`` and ``d_near_dynamic`` null is the paper's reading (each N threshold
    is ``d_m``).

    Attributes:
        static_levels: Levels of each static sector feature (s_l, s_f, s_r): 2 is the
            paper's F / N (N within ``d_near_static``); 3 splits N into N and VN ("very
            near", within ``d_very_near_static``), so S1, S2 and the single structure's
            state tell a face one step ahead from one far enough to step toward. Shared
            by every learner (the sensing is).
        sectors: How Eq. 21 (and Eq. 22, "the same form") grades the three sectors:
            ``per_sector`` (each N or F by its own distance, the default) or ``min`` (the
            paper's formula: all three N when the least of them is within the threshold,
            else all F).
        d_very_near_static: The VN threshold (m) with ``static_levels: 3``; null: half
            the static N threshold (``d_near_static``, else ``d_m``). Ignored at 2.
    """

    key: ClassVar[str] = "subtasks"
    name: str
    rules: str
    theta: Annotated[str, Literal["signed", "binary"]]
    theta_zero_deg: Annotated[float, Interval(ge=0, lt=180)]
    sensor_range: Annotated[float, Gt(0)]
    d_m: Annotated[float, Gt(0)]
    d_near_static: Annotated[float | None, Gt(0)]
    d_near_dynamic: Annotated[float | None, Gt(0)]
    static_levels: Annotated[int, Interval(ge=2, le=3)]
    sectors: Annotated[str, Literal["per_sector", "min"]]
    d_very_near_static: Annotated[float | None, Gt(0)]
    target_near: Annotated[float, Gt(0)]
    theta_ds_deg: Annotated[float, Interval(ge=0, le=180)]
    danger: Annotated[str, Literal["heading", "course"]]
    course_clearance: Annotated[float, Ge(0)]
    course_horizon_s: Annotated[float, Gt(0)]
    front_half_deg: Annotated[float, Gt(0)]
    side_deg: Annotated[float, Gt(0)]
    mover_side_deg: float | None
    walls_are_obstacles: bool

    @property
    def near_static(self) -> float:
        """The static N threshold in use: ``d_near_static``, else ``d_m``."""
        return float(self.d_m if self.d_near_static is None else self.d_near_static)

    @property
    def near_dynamic(self) -> float:
        """The moving N threshold in use: ``d_near_dynamic``, else ``d_m``."""
        return float(self.d_m if self.d_near_dynamic is None else self.d_near_dynamic)

    @property
    def very_near_static(self) -> float:
        """The VN threshold in use: ``d_very_near_static``, else half of
        :attr:`near_static`."""
        return float(self.near_static / 2 if self.d_very_near_static is None
                     else self.d_very_near_static)

    def check(self) -> None:
        """The thresholds inside the sensor's range, the sectors in order. Whether the
        thresholds clear the robot's ``d_s`` is :mod:`hcnm_lab.config.validate`'s."""
        for k in ("d_m", "d_near_static", "d_near_dynamic"):
            v = getattr(self, k)
            # Nothing in range reads as the range, so every sector would read N.
            require(f"subtasks.{k}", v is None or v < self.sensor_range,
                    f"must be below subtasks.sensor_range ({self.sensor_range}); got {v}")
        if self.d_very_near_static is not None:
            require("subtasks.d_very_near_static", self.d_very_near_static < self.near_static,
                    f"must be below the static N threshold ({self.near_static}); "
                    f"got {self.d_very_near_static}")
        require("subtasks.side_deg", self.front_half_deg < self.side_deg <= 180,
                "must lie between front_half_deg and 180 (180: the sides meet behind)")
        require("subtasks.mover_side_deg", self.mover_side_deg is None
                or self.front_half_deg < self.mover_side_deg <= 180,
                "must lie between front_half_deg and 180 (or be null: side_deg)")


@dataclass
class RobotCfg(Block):
    """The robot's body and motion. Robot plugins subclass this for their parameters,
    with their own bounds declared on their fields (:class:`Block`) and what needs the clock in
    :meth:`check_clock`; the shared body values are checked with the clock in
    :func:`hcnm_lab.config.validate.validate_common`. The disk's values are written once,
    in conf/robot/disk.yaml: here a key missing from a robot's file is an error."""

    key: ClassVar[str] = "robot"
    name: str
    radius: float
    speed: float
    v_max: float
    turn_rate_deg_s: float
    d_s: float

    def check_clock(self, dt: float) -> None:
        """What this robot needs of ``sim.dt`` (nothing, for the disk)."""


@dataclass
class LearnerCfg(Block):
    """What every learner's parameters hold: the keys the hierarchy builder and the warm
    start read (:func:`hcnm_lab.config.build.build_world`). Learner plugins subclass this for
    their own parameters, declaring each value's bounds on its field
    (``Annotated[float, Gt(0)]``) and what relates values in :meth:`Block.check`.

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
    """Where records go: ``mlflow`` (default), ``console`` or ``none``. Each one's values
    are written once, in its conf/tracking/ file: here a key missing from it is an error."""

    name: str
    uri: str | None
    experiment: str | None
    artifacts: bool
    figures: bool | None
    progress: bool | None
    background: bool
    flush_interval_s: Annotated[float, Ge(0)]


@dataclass
class ExperimentCfg:
    """An experiment preset: a name, and for ``transfer`` the phases it runs: ``phases``,
    or ``arms`` (name -> phases) of which a job runs the one named ``arm``; for
    ``readings``, the ``readings`` (name -> overrides for ``all`` learners or one) of
    which every phase takes the one named ``reading`` (:mod:`hcnm_lab.config.experiments`)."""

    name: str | None = None
    phases: list[dict[str, Any]] = field(default_factory=list)
    arms: dict[str, Any] = field(default_factory=dict)
    arm: str | None = None
    reading: str | None = None
    readings: dict[str, Any] = field(default_factory=dict)
