"""Scenario kinds: how an ``env`` config becomes a :class:`Scene`.

``literal`` (the default) takes the geometry written in the YAML file; ``random_field``
scatters many obstacles from its ``params`` (for the scaled benchmark scene).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np
import shapely

from hcnm_lab.core.errors import ConfigError, require_positive
from hcnm_lab.core.registry import SCENARIOS
from hcnm_lab.core.schema import (
    DynamicObstacleCfg,
    EnvCfg,
    MoverBodyCfg,
    ObstacleCfg,
    RandomFieldCfg,
)
from hcnm_lab.engine.world import (
    BODY_SHAPES,
    SHAPES,
    DynamicObstacle,
    Scene,
    make_body,
    make_polygon,
)

#: Held-out scenes (conf/env/heldout_*.yaml, ``env=<name>``): the paper's family, never
#: used for tuning; for measuring how learners generalise.
HELDOUT_SCENES = ("heldout_static_mirror", "heldout_dynamic_mirror", "heldout_mixed_mirror",
                  "heldout_utrap_mirror", "heldout_mixed_swap", "heldout_bent_corridor",
                  "heldout_clutter", "heldout_gap_mover", "heldout_two_crossers",
                  "heldout_timed_door")


def build_scene(cfg: EnvCfg, walls_are_obstacles: bool = True) -> Scene:
    """The scene for an env config, through its ``kind``'s builder, at its ``scale``."""
    return SCENARIOS.get(cfg.kind).obj(scaled(cfg), walls_are_obstacles)


def scaled(cfg: EnvCfg) -> EnvCfg:
    """``cfg`` with every length multiplied by ``cfg.scale`` (and ``scale`` 1): the
    arena, start and goal, each obstacle's vertices, holes, center, size, radius, points
    and thickness, each mover's path, start point, radius and body. Angles, the goal
    tolerance (the robot's arrival, not the scene's), speeds, pauses and delays stay.

    Raises:
        ConfigError: A scale that is not a positive number, or a scale other than 1 on
            a scene that is not ``literal`` (its builder places its own geometry).
    """
    k = cfg.scale
    if k == 1.0:
        return cfg
    require_positive("env.scale", k)
    if cfg.kind != "literal":
        raise ConfigError("env.scale", f"only a literal scene can be scaled; env.kind is "
                          f"{cfg.kind!r}")

    def pts(v: Any) -> Any:
        return None if v is None else (float(v) * k if isinstance(v, int | float)
                                       else [pts(x) for x in v])

    def shape(o: Any) -> Any:
        return replace(o, **{f: pts(getattr(o, f)) for f in _LENGTHS if hasattr(o, f)})

    movers = [replace(d, path=pts(d.path), radius=pts(d.radius),
                      start_point=pts(d.start_point),
                      body=None if d.body is None else shape(d.body))
              for d in cfg.dynamic_obstacles]
    return replace(cfg, scale=1.0, arena=pts(cfg.arena),
                   start=replace(cfg.start, x=cfg.start.x * k, y=cfg.start.y * k),
                   goal=replace(cfg.goal, x=cfg.goal.x * k, y=cfg.goal.y * k),
                   obstacles=[shape(o) for o in cfg.obstacles], dynamic_obstacles=movers)


#: The fields of an obstacle (or a mover's body) that are lengths or points.
_LENGTHS = ("vertices", "holes", "center", "size", "radius", "points", "thickness")


@SCENARIOS.register("literal")
def literal(cfg: EnvCfg, walls_are_obstacles: bool = True) -> Scene:
    """Geometry exactly as written in the env file."""
    polys = [make_polygon(o.shape, **shape_keys(o)) for o in cfg.obstacles]
    movers = [mover(d) for d in cfg.dynamic_obstacles]
    return Scene(
        name=cfg.name,
        width=float(cfg.arena[0]),
        height=float(cfg.arena[1]),
        start=(float(cfg.start.x), float(cfg.start.y), math.radians(cfg.start.heading_deg)),
        goal=(float(cfg.goal.x), float(cfg.goal.y)),
        goal_tolerance=float(cfg.goal_tolerance),
        obstacles=polys,
        dynamic=movers,
        walls_are_obstacles=walls_are_obstacles,
    )


def shape_keys(o: ObstacleCfg | MoverBodyCfg, table: dict = SHAPES) -> dict[str, Any]:
    """The keys of an obstacle entry (or, with ``BODY_SHAPES``, a mover's body) that its
    shape takes."""
    spec = table.get(o.shape)
    names = [*spec.keys, *spec.optional] if spec else []
    return {k: getattr(o, k) for k in names if getattr(o, k, None) is not None}


#: The radius a mover had when ``radius`` had a default: a config logged then (a run
#: rebuilt by the report or the animation) may give neither radius nor body.
FORMER_DEFAULT_RADIUS = 0.25


def mover(d: DynamicObstacleCfg) -> DynamicObstacle:
    """The moving obstacle of one ``dynamic_obstacles`` entry (validated: a disk of
    ``radius`` or a ``body``; neither, in a config logged before that, is the disk of
    :data:`FORMER_DEFAULT_RADIUS` it was then)."""
    b = d.body
    radius = 0.0 if b is not None else FORMER_DEFAULT_RADIUS if d.radius is None else d.radius
    return DynamicObstacle(
        np.asarray(d.path, dtype=float), float(radius), float(d.speed), d.mode, d.name,
        speeds=tuple(map(float, d.speeds)) if d.speeds else None,
        pauses=tuple(map(float, d.pauses)) if d.pauses else None,
        delay_s=float(d.delay_s), phase=float(d.phase),
        start_point=tuple(map(float, d.start_point)) if d.start_point is not None else None,
        body=None if b is None else make_body(b.shape, **shape_keys(b, BODY_SHAPES)),
        rotate=True if b is None else bool(b.rotate))


#: Random positions tried per obstacle a ``random_field`` places, before it says the
#: arena has no room for them clear of the start and the goal.
TRIES_PER_OBSTACLE = 100


@SCENARIOS.register("random_field", params=RandomFieldCfg)
def random_field(cfg: EnvCfg, walls_are_obstacles: bool = True) -> Scene:
    """The literal geometry plus ``params.n_static`` random boxes and circles and
    ``params.n_dynamic`` movers, kept clear of start and goal (seeded by
    ``params.seed``; :class:`~hcnm_lab.core.schema.RandomFieldCfg`).

    Raises:
        ConfigError: The obstacles do not fit clear of the start and the goal
            (``TRIES_PER_OBSTACLE`` random positions each).
    """
    base = literal(cfg, walls_are_obstacles)
    p = RandomFieldCfg(**dict(cfg.params))
    rng = np.random.default_rng(p.seed)
    n_static, n_dyn, size, keep_clear = p.n_static, p.n_dynamic, float(p.size), p.keep_clear
    w, h = base.width, base.height
    anchors = [shapely.Point(base.start[:2]), shapely.Point(base.goal)]
    polys = list(base.obstacles)
    tries = TRIES_PER_OBSTACLE * n_static
    while len(polys) < n_static + len(base.obstacles):
        if tries == 0:
            raise ConfigError("env.params", f"placed {len(polys) - len(base.obstacles)} of "
                              f"n_static = {n_static} obstacles more than keep_clear = "
                              f"{keep_clear:g} m from the start and the goal; fewer, or a "
                              "smaller keep_clear")
        tries -= 1
        cx, cy = rng.uniform(size, w - size), rng.uniform(size, h - size)
        if any(a.distance(shapely.Point(cx, cy)) < keep_clear for a in anchors):
            continue
        if rng.random() < 0.5:
            poly = make_polygon("circle", center=[cx, cy], radius=size * rng.uniform(0.3, 0.5))
        else:
            poly = make_polygon("box", center=[cx, cy], size=list(rng.uniform(0.3, 1.0, 2) * size),
                                angle_deg=float(rng.uniform(0, 180)))
        polys.append(poly)
    movers = list(base.dynamic)
    for _ in range(n_dyn):
        a = rng.uniform([0.5, 0.5], [w - 0.5, h - 0.5])
        b = rng.uniform([0.5, 0.5], [w - 0.5, h - 0.5])
        movers.append(DynamicObstacle(np.array([a, b]), 0.2, float(rng.uniform(0.1, 0.3))))
    base.obstacles = polys
    base.dynamic = movers
    return base
