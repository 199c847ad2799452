"""From a composed Hydra config to typed, validated settings and a ready :class:`World`.

Every check runs before any simulation starts; each failure is one line naming the
config key and what would be right (:class:`hcnm_lab.core.errors.ConfigError`).
"""

from __future__ import annotations

import copy
import dataclasses
import json
import sys
import types
import typing
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from omegaconf import DictConfig, ListConfig, OmegaConf
from omegaconf.errors import MissingMandatoryValue, OmegaConfBaseException

from hcnm_lab.core.errors import ConfigError, require_positive, shown
from hcnm_lab.core.files import load_json
from hcnm_lab.core.memo import content_key, remembered
from hcnm_lab.core.registry import LEARNERS, ROBOTS, SCENARIOS, SUBTASK_RULES, TRACKERS, Registry
from hcnm_lab.core.schema import (
    EnvCfg,
    ExperimentCfg,
    LearnerCfg,
    OrientationCfg,
    RobotCfg,
    SimCfg,
    SubtasksCfg,
    TrackingCfg,
)
from hcnm_lab.learning.behaviours import Behaviour, parse_behaviours
from hcnm_lab.sensing.states import SUBTASKS


@dataclass
class BehaviourTable:
    """A parsed behaviour table: one tree per sub-task."""

    name: str
    stand_still_s: float
    subtasks: dict[str, list[Behaviour]]


@dataclass
class Settings:
    """A whole run's validated configuration."""

    seed: int
    max_rounds: int
    eval_rounds: int
    resume: bool
    sim: SimCfg
    orientation: OrientationCfg
    env: EnvCfg
    subtasks: SubtasksCfg
    behaviours: BehaviourTable
    robot: RobotCfg
    learner: LearnerCfg
    tracking: TrackingCfg
    experiment: ExperimentCfg = field(default_factory=ExperimentCfg)


#: The keys a composed config may hold at its top: the fields of :class:`Settings`.
TOP_KEYS = frozenset(f.name for f in dataclasses.fields(Settings))


#: Blocks already built in this process, by schema, key and content (:func:`typed`).
_TYPED: dict[tuple[type, str, str], Any] = {}
#: The warnings of a scene already validated in this process, by scene and body.
_SCENE_WARNINGS: dict[tuple, list] = {}


def typed(schema: type, data: Any, key: str) -> Any:
    """``data`` merged into dataclass ``schema``; type errors, missing required values
    and unknown keys raise a one-line :class:`ConfigError` naming ``key.<sub key>``,
    with list indices (``env.obstacles[0].radius``).

    OmegaConf's structured merge is most of a sweep job's set-up (about 40 ms a job, every
    block every job, though the jobs of a sweep differ in a seed or a group), so a block
    built once in this process is copied for the same content again (a deep copy: a job
    never shares a block with another). Only blocks that were built are kept: a bad one
    is checked, and raises, every time."""
    if data is None:
        data = {}
    if not isinstance(data, dict | DictConfig):
        raise ConfigError(key, f"must be a mapping; got {shown(data)}")
    try:
        seen = (schema, key, json.dumps(OmegaConf.to_container(data, resolve=True)
                                        if isinstance(data, DictConfig) else data,
                                        sort_keys=True, default=repr))
    except Exception:  # noqa: BLE001 (not a key: build it, and let the build say what is wrong)
        seen = None
    if seen is None:
        return _typed(schema, data, key)
    return copy.deepcopy(remembered(_TYPED, seen, lambda: _typed(schema, data, key)))


def _typed(schema: type, data: Any, key: str) -> Any:
    try:
        merged = OmegaConf.merge(OmegaConf.structured(schema), data)
        return OmegaConf.to_object(merged)
    except OmegaConfBaseException as e:
        # name the nested block (and list entry) at fault when one is: the parts are
        # checked one by one only on failure, since a valid config (every job of a
        # sweep) would pay for the check twice
        _typed_parts(schema, data, key)
        sub = getattr(e, "full_key", None) or ""
        msg = str(getattr(e, "msg", e)).splitlines()[0]
        if "not in" in msg and "Key '" in msg:
            fields = ", ".join(f.name for f in dataclasses.fields(schema))
            msg = f"unknown key; known keys: {fields}"
        elif isinstance(e, MissingMandatoryValue):
            msg = "missing; this key is required"
        raise ConfigError(f"{key}.{sub}" if sub else key, msg) from None


def _typed_parts(schema: type, data: Any, key: str) -> None:
    """Check the nested dataclass blocks of ``data`` (and lists of them) one by one, so
    an error names its own path: OmegaConf loses the index of a list entry."""
    try:
        hints = typing.get_type_hints(schema)
    except (NameError, TypeError):  # a plugin's annotations that do not resolve here
        return
    for f in dataclasses.fields(schema):
        value = _given(data, f.name)
        if value is not None:
            _typed_part(_block_of(hints[f.name]), value, f"{key}.{f.name}")


def _given(data: Any, name: str) -> Any:
    """``data``'s value for ``name`` if it holds one a block could be built from (not
    missing, None or text: those the whole merge reports)."""
    if name not in data or (isinstance(data, DictConfig) and OmegaConf.is_missing(data, name)):
        return None
    value = data[name]
    return None if isinstance(value, str) else value


def _typed_part(hint: Any, value: Any, path: str) -> None:
    """Build ``value`` as the block ``hint`` names, or each entry of a list of blocks."""
    if dataclasses.is_dataclass(hint):
        typed(hint, value, path)
    elif typing.get_origin(hint) is list and isinstance(value, list | ListConfig):
        (item,) = typing.get_args(hint) or (None,)
        if dataclasses.is_dataclass(item):
            for i, entry in enumerate(value):
                typed(item, entry, f"{path}[{i}]")


def _block_of(hint: Any) -> Any:
    """The dataclass of an optional block (``X | None``), else the hint itself."""
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        blocks = [a for a in typing.get_args(hint) if dataclasses.is_dataclass(a)]
        if len(blocks) == 1:
            return blocks[0]
    return hint


def _entry_params(reg: Registry, data: Any, key: str) -> Any:
    name = data.get("name") if isinstance(data, dict | DictConfig) else None
    if name is None:
        raise ConfigError(f"{key}.name", f"missing; choose one of {', '.join(reg.names())}")
    if name not in reg:
        raise ConfigError(f"{key}.name", reg.unknown_message(name))
    entry = reg.get(name)
    return typed(entry.params, data, key) if entry.params else OmegaConf.to_container(data)


def parse_behaviour_table(data: Any) -> BehaviourTable:
    """The ``behaviours`` block as trees, one per sub-task."""
    if isinstance(data, DictConfig):
        data = OmegaConf.to_container(data, resolve=True)
    if not isinstance(data, dict):
        raise ConfigError("behaviours", "must be a mapping with name, stand_still_s, subtasks")
    unknown = set(data) - {"name", "stand_still_s", "subtasks"}
    if unknown:
        raise ConfigError(f"behaviours.{sorted(unknown)[0]}",
                          "unknown key; known keys: name, stand_still_s, subtasks")
    subs = data.get("subtasks") or {}
    missing = [s for s in SUBTASKS if s not in subs]
    if missing:
        raise ConfigError(f"behaviours.subtasks.{missing[0]}",
                          f"missing; a table needs a tree for each of {', '.join(SUBTASKS)}")
    extra = set(subs) - set(SUBTASKS)
    if extra:
        raise ConfigError(f"behaviours.subtasks.{sorted(extra)[0]}",
                          f"unknown sub-task; known: {', '.join(SUBTASKS)}")
    stand = data.get("stand_still_s", 0.5)
    require_positive("behaviours.stand_still_s", stand)
    trees = {s: parse_behaviours(subs[s], f"behaviours.subtasks.{s}") for s in SUBTASKS}
    return BehaviourTable(str(data.get("name", "custom")), float(stand), trees)


def settings_from(cfg: DictConfig | dict, overrides: Sequence[str] = ()) -> Settings:
    """Validate a composed config into :class:`Settings` (no simulation happens).

    A function of its arguments only: the same ``cfg`` and ``overrides`` give the same
    settings inside a Hydra job and outside one.

    Args:
        cfg: A composed config (:func:`hcnm_lab.config.composition.compose`'s is resolved already).
        overrides: The overrides ``cfg`` was composed with, if it is not resolved yet
            (:func:`hcnm_lab.config.scene_file.resolve`).

    Raises:
        ConfigError: The first problem found, as one line naming its key.
    """
    if not isinstance(cfg, DictConfig):
        cfg = OmegaConf.create(cfg)
    from hcnm_lab.config.scene_file import resolve

    resolve(cfg, overrides)  # env.file=path read into cfg.env (in place), env.name checked
    _check_top_level(cfg)
    sim = typed(SimCfg, cfg.get("sim"), "sim")
    orient = typed(OrientationCfg, cfg.get("orientation"), "orientation")
    env = typed(EnvCfg, cfg.get("env"), "env")
    _check_kind_params(env)
    sub = typed(SubtasksCfg, cfg.get("subtasks"), "subtasks")
    if sub.rules not in SUBTASK_RULES:
        raise ConfigError("subtasks.rules", SUBTASK_RULES.unknown_message(sub.rules))
    robot = _entry_params(ROBOTS, cfg.get("robot"), "robot")
    learner = _entry_params(LEARNERS, cfg.get("learner"), "learner")
    if getattr(learner, "init_from", None):  # a file refused here leaves nothing stored
        load_json(learner.init_from, "learner.init_from", "learner state")
    tracking = typed(TrackingCfg, cfg.get("tracking"), "tracking")
    if tracking.name not in TRACKERS:
        raise ConfigError("tracking.name", TRACKERS.unknown_message(tracking.name))
    behaviours = parse_behaviour_table(cfg.get("behaviours"))
    experiment = typed(ExperimentCfg, cfg.get("experiment"), "experiment")
    _check_scene(cfg, sim, env, sub, robot)
    return Settings(int(cfg.seed), int(cfg.max_rounds), int(cfg.eval_rounds),
                    bool(cfg.get("resume", False)), sim, orient, env, sub, behaviours, robot,
                    learner, tracking, experiment)


def _check_kind_params(env: EnvCfg) -> None:
    """``env.params`` against the block its scenario kind declares (a ``random_field``'s
    counts and sizes, bounded), if it declares one."""
    import hcnm_lab.engine.scenarios  # noqa: F401  (registers the built-in kinds)

    params = SCENARIOS.get(env.kind).params if env.kind in SCENARIOS else None
    if params is not None:
        typed(params, env.params, "env.params")


def _check_top_level(cfg: DictConfig) -> None:
    """No unknown top-level key; ``seed``, ``max_rounds`` and ``eval_rounds`` whole."""
    unknown = set(cfg.keys()) - TOP_KEYS
    if unknown:
        raise ConfigError(sorted(unknown)[0],
                          f"unknown top-level key; known: {', '.join(sorted(TOP_KEYS))}")
    for k in ("seed", "max_rounds", "eval_rounds"):
        v = cfg.get(k)
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise ConfigError(k, f"must be a whole number >= 0; got {shown(v)}")
    if cfg.max_rounds < 1:
        raise ConfigError("max_rounds", f"must be at least 1; got {cfg.max_rounds}")


def _check_scene(cfg: DictConfig, sim: SimCfg, env: EnvCfg, sub: SubtasksCfg,
                 robot: Any) -> None:
    """The checks across blocks, the round's limit by its one rule (written back to
    ``cfg``, so the record says what the run plays), and a literal scene's geometry
    (checked once per scene and body; its warnings said every time)."""
    from hcnm_lab.config.scene_file import round_time_limit
    from hcnm_lab.config.validate import validate_blocks, validate_scene_config
    from hcnm_lab.engine.scenarios import scaled

    validate_blocks(sim, env, sub, robot)
    scaled(env)  # a bad env.scale fails here, before a run exists
    # resolve() applied the command line's part of the rule to the scene's limit
    sim.round_time_limit_s = float(round_time_limit(sim.round_time_limit_s,
                                                    env.round_time_limit_s))
    if isinstance(cfg.get("sim"), DictConfig) \
            and cfg.sim.round_time_limit_s != sim.round_time_limit_s:
        cfg.sim.round_time_limit_s = sim.round_time_limit_s
    if env.kind != "literal":
        return
    warnings = remembered(
        _SCENE_WARNINGS, (content_key(env), robot.radius, robot.d_s, sub.d_m, sim.dt),
        lambda: validate_scene_config(scaled(env), robot.radius, robot.d_s, sub.d_m, sim.dt))
    for warning in warnings:
        print(f"warning: {warning}", file=sys.stderr)


def seeds(seed: int) -> dict[str, np.random.Generator]:
    """Independent generators per component, derived from the run's seed (STYLE 5)."""
    children = np.random.SeedSequence(seed).spawn(4)
    return {name: np.random.default_rng(s)
            for name, s in zip(("learner", "robot", "scene", "spare"), children, strict=True)}
