"""The fish in the engine: its length counts for collisions, recovery, determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hcnm_lab.core.schema import EnvCfg, RobotCfg
from hcnm_lab.engine.robots import Command, DiskRobot
from hcnm_lab.engine.scenarios import build_scene
from hcnm_lab.engine.sim import Engine
from hcnm_lab.testing import conf_block
from omegaconf import OmegaConf

from hcnm_lab_fish.fish import FishCfg, FishRobot

DT = 0.1
LIMIT = 300.0  # seconds: a round these tests never reach the end of


def scene(start, obstacles):
    data = {"name": "t", "arena": [4.0, 4.0], "goal": {"x": 3.5, "y": 3.5},
            "start": {"x": start[0], "y": start[1], "heading_deg": start[2]},
            "obstacles": obstacles}
    cfg = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(EnvCfg), data))
    return build_scene(cfg, walls_are_obstacles=True)


def run(engine, cmd):
    env = engine.env
    ev = engine.execute(cmd)
    env.run(until=ev)
    return ev.value


# A box 0.15 m to the left of the robot's centre line, level with its head.
BOX = [{"shape": "box", "center": [2.0, 2.2], "size": [0.4, 0.1]}]


def test_the_body_length_collides_where_a_disk_of_its_width_does_not():
    sc = scene((2.0, 2.0, 0.0), BOX)  # facing +x; the box is 0.2 m to the left
    cmd = Command(math.radians(90), 0.0, 0)  # turn left in place: the head swings into it
    fish = Engine(sc, FishRobot(conf_block(FishCfg, "robot", "robot=fish"), DT), DT, LIMIT)
    disk = Engine(sc, DiskRobot(conf_block(RobotCfg, "robot", radius=0.05, d_s=0.05), DT), DT, LIMIT)
    fish.reset(), disk.reset()
    assert not fish.field.collides(2.0, 2.0)  # the centre is clear of the box
    assert run(fish, cmd).collided
    assert not run(disk, cmd).collided


def test_after_a_turning_collision_the_fish_turns_back_to_a_free_pose():
    sc = scene((2.0, 2.0, 0.0), BOX)
    eng = Engine(sc, FishRobot(conf_block(FishCfg, "robot", "robot=fish"), DT), DT, LIMIT)
    eng.reset()
    out = run(eng, Command(math.radians(90), 0.0, 0))
    assert out.collided
    robot, s = eng.robot, eng.state
    # The recovery hook took back the colliding tick's turn: the body is free again.
    assert not any(eng.field.collides(x, y) for x, y in robot.bodies(s, eng.tick))
    assert 0.0 < robot.mean_heading(s) < math.radians(90)  # it kept the part it could turn


@pytest.mark.slow
def test_fish_rounds_are_deterministic_and_ignore_the_rng(compose_cfg):
    from hcnm_lab.config.assemble import assemble
    from hcnm_lab.runner import play_round

    def trajectory(robot_seed):
        s, w = assemble(["env=fishpond", "robot=fish", "subtasks=pond",
                         "sim.round_time_limit_s=60"])
        w.engine.robot = FishRobot(s.robot, s.sim.dt, np.random.default_rng(robot_seed))
        return play_round(w).trajectory

    a, b, c = trajectory(1), trajectory(1), trajectory(2)
    assert len(a) > 100
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, c)
