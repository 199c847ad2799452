"""A run's layout as plain data: what writers and figures need to know of a run's scene
and learner, built once when the world is built, so that tracking never sees the
simulation's objects (the engine, the learner) and the layout can be pickled to the
tracking helper process."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True)
class MoverLayout:
    """A dynamic obstacle as drawn: its path, radius and mode (``loop``, ...), where it
    is at t = 0 (``start``) and, for a polygon body, its outline there (world vertices;
    None for a disk of ``radius``)."""

    waypoints: np.ndarray
    radius: float
    mode: str = ""
    start: tuple[float, float] = (0.0, 0.0)
    outline: np.ndarray | None = None


@dataclass(frozen=True)
class SceneLayout:
    """What the figures draw of a scene (:func:`hcnm_lab.figures.run.draw_scene`): size,
    static obstacles (shapely polygons), start (x, y, heading), goal, and the movers."""

    width: float
    height: float
    obstacles: list[Any]
    start: tuple[float, float, float]
    goal: tuple[float, float]
    goal_tolerance: float = 0.0
    dynamic: list[MoverLayout] = field(default_factory=list)


@dataclass(frozen=True)
class RunLayout:
    """The run's scene and, per sub-task, its behaviour paths (Eq. 4) in the learner's
    order."""

    scene: SceneLayout
    paths: dict[str, list[str]]


def scene_layout(scene: Any) -> SceneLayout:
    """The :class:`SceneLayout` of an :class:`hcnm_lab.engine.world.Scene` (or any object
    with its attributes)."""
    return SceneLayout(
        width=scene.width, height=scene.height, obstacles=list(scene.obstacles),
        start=tuple(scene.start), goal=tuple(scene.goal),
        goal_tolerance=float(getattr(scene, "goal_tolerance", 0.0) or 0.0),
        dynamic=[mover_layout(d) for d in getattr(scene, "dynamic", []) or []])


def mover_layout(d: Any) -> MoverLayout:
    """The :class:`MoverLayout` of an :class:`hcnm_lab.engine.world.DynamicObstacle`: its
    body where its track puts it at t = 0."""
    x, y, h = d.start_pose()
    return MoverLayout(np.asarray(d.waypoints, dtype=float), float(d.radius),
                       getattr(d, "mode", ""), (x, y), d.outline_at(x, y, h))


def behaviour_paths(learner: Any) -> dict[str, list[str]]:
    """Sub-task -> its behaviour paths (Eq. 4), in the learner's order."""
    h = learner.h
    return {br.name: [name for name, _ in h.paths(b)] for b, br in enumerate(h.branches)}


def run_layout(world: Any) -> RunLayout:
    """The layout of a built :class:`hcnm_lab.runner.World`."""
    return RunLayout(scene_layout(world.engine.scene), behaviour_paths(world.learner))
