"""Assemble a :class:`hcnm_lab.runner.World` from validated settings."""

from __future__ import annotations

import dataclasses
import math

from hcnm_lab.config.settings import Settings, seeds
from hcnm_lab.core.memo import content_key, remembered
from hcnm_lab.core.registry import LEARNERS, ROBOTS
from hcnm_lab.engine.scenarios import build_scene
from hcnm_lab.engine.sim import Engine
from hcnm_lab.learning.hierarchy import build_hierarchy
from hcnm_lab.learning.orientation import Orientation
from hcnm_lab.runner import World
from hcnm_lab.sensing.sensor import Sensor
from hcnm_lab.sensing.states import StateSpace

#: Shortest-path lengths measured in this process, by scene content and body (a sweep
#: worker builds the same scene for job after job; the visibility graph takes ~20 ms).
_SHORTEST: dict[tuple[str, bool, float], float] = {}


def build_world(s: Settings, record: bool = True, path_ratio: bool = True) -> World:
    """Scene, robot, engine, sensor, state space and learner for one run."""
    rngs = seeds(s.seed)
    scene = build_scene(s.env, s.subtasks.walls_are_obstacles)
    robot = ROBOTS.get(s.robot.name).obj(s.robot, s.sim.dt, rngs["robot"])
    engine = Engine(scene, robot, s.sim.dt, s.sim.round_time_limit_s, record=record,
                    recovery=s.sim.recovery, engine=s.sim.engine)
    sensor = Sensor(scene, robot.body_radius, s.subtasks.sensor_range,
                    s.subtasks.front_half_deg, s.subtasks.side_deg,
                    collision_inflate=engine.inflate,
                    mover_side_deg=s.subtasks.mover_side_deg, robot_speed=s.robot.speed,
                    course_horizon_s=(s.subtasks.course_horizon_s
                                      if s.subtasks.danger == "course" else None))
    space = StateSpace(s.subtasks)
    o = s.orientation
    orient = Orientation(o.gamma, o.zeta, o.w_head, o.w_obs, o.w_danger,
                         max(scene.start_goal_distance, 1e-9), s.subtasks.d_m, s.robot.d_s,
                         math.radians(s.subtasks.theta_ds_deg), space.d_near_static,
                         space.d_near_dynamic, space.danger)
    lp = s.learner
    if getattr(lp, "mover_cooling", None) is not None and scene.dynamic:
        lp = dataclasses.replace(lp, cooling=lp.mover_cooling)  # the paper's lambda with a mover
    hierarchy = build_hierarchy(s.behaviours.subtasks, space, lp.structure,
                                lp.condition_on_state, lp.single_error)
    learner = LEARNERS.get(lp.name).obj(lp, hierarchy, space, orient, rngs["learner"])
    if lp.init_from:
        learner.load(lp.init_from)
    stand = int(round(s.behaviours.stand_still_s / s.sim.dt))
    shortest = math.nan
    if path_ratio and s.env.kind == "literal":
        from hcnm_lab.planning import shortest_path_length

        shortest = remembered(
            _SHORTEST, (content_key(s.env), s.subtasks.walls_are_obstacles, engine.inflate),
            lambda: shortest_path_length(scene, engine.inflate))
    return World(engine, sensor, space, learner, max(stand, 1), shortest)

