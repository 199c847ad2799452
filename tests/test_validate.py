"""Config checks that types cannot express (hcnm_lab.validate)."""

from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf

from hcnm_lab.engine.scenarios import literal
from hcnm_lab.engine.world import DynamicObstacle
from hcnm_lab.errors import ConfigError
from hcnm_lab.registry import SCENARIOS
from hcnm_lab.schema import DynamicObstacleCfg, EnvCfg, ObstacleCfg, PointCfg, PoseCfg
from hcnm_lab.validate import validate_common, validate_scene_config

ENV_DIR = Path(__file__).resolve().parents[1] / "conf" / "env"
PAPER_SCENES = ["static", "dynamic", "mixed", "utrap"]
R, D_S, D_M, DT = 0.25, 0.1, 0.9, 0.1


def load_env(name: str) -> EnvCfg:
    return OmegaConf.to_object(
        OmegaConf.merge(OmegaConf.structured(EnvCfg), OmegaConf.load(ENV_DIR / f"{name}.yaml"))
    )


def good_env() -> EnvCfg:
    return EnvCfg(
        name="t",
        arena=[10.0, 10.0],
        start=PoseCfg(1.5, 1.5, 45.0),
        goal=PointCfg(8.5, 8.5),
        obstacles=[
            ObstacleCfg(shape="box", center=[5.0, 5.0], size=[1.0, 1.0], name="b"),
            ObstacleCfg(shape="circle", center=[3.0, 7.0], radius=0.5),
            ObstacleCfg(shape="polygon", vertices=[[7.0, 2.0], [8.0, 2.0], [7.5, 3.0]]),
        ],
        dynamic_obstacles=[DynamicObstacleCfg(path=[[2.0, 8.0], [5.0, 8.0]], name="m")],
    )


def check(env: EnvCfg, key: str, fragment: str) -> None:
    with pytest.raises(ConfigError) as info:
        validate_scene_config(env, R, D_S, D_M, DT)
    err = info.value
    assert err.key == key
    assert fragment in err.message
    assert "\n" not in str(err)
    assert str(err).startswith(f"{key}: ")


def test_good_env_passes():
    validate_scene_config(good_env(), R, D_S, D_M, DT)


@pytest.mark.parametrize("name", PAPER_SCENES)
def test_paper_scenes_pass(name):
    validate_scene_config(load_env(name), R, D_S, D_M, DT)


def test_arena_size_must_be_positive():
    env = good_env()
    env.arena = [10.0, -1.0]
    check(env, "env.arena", "positive")


def test_arena_must_be_a_pair():
    env = good_env()
    env.arena = [10.0]
    check(env, "env.arena", "[width, height]")


def test_goal_tolerance_must_be_positive():
    env = good_env()
    env.goal_tolerance = 0.0
    check(env, "env.goal_tolerance", "positive")


def test_box_size_must_be_positive():
    env = good_env()
    env.obstacles[0].size = [1.0, 0.0]
    check(env, "env.obstacles[0].size", "positive")


def test_circle_radius_must_be_positive():
    env = good_env()
    env.obstacles[1].radius = -0.5
    check(env, "env.obstacles[1].radius", "positive")


def test_polygon_needs_three_vertices():
    env = good_env()
    env.obstacles[2].vertices = [[7.0, 2.0], [8.0, 2.0]]
    check(env, "env.obstacles[2].vertices", "at least 3")


def test_polygon_must_be_valid():
    env = good_env()
    env.obstacles[2].vertices = [[6.0, 2.0], [8.0, 4.0], [8.0, 2.0], [6.0, 4.0]]  # a bow tie
    check(env, "env.obstacles[2].vertices", "Self-intersection")


def test_vertices_must_be_number_pairs():
    env = good_env()
    env.obstacles[2].vertices = [[7.0, 2.0], [8.0], [7.5, 3.0]]
    check(env, "env.obstacles[2].vertices[1]", "pair of numbers")
    env.obstacles[2].vertices = [[7.0, 2.0], ["x", 2.0], [7.5, 3.0]]
    check(env, "env.obstacles[2].vertices[1]", "pair of numbers")


def test_obstacle_must_lie_inside_the_arena():
    env = good_env()
    env.obstacles[0].center = [9.8, 5.0]
    check(env, "env.obstacles[0]", "outside the arena")


def test_unknown_shape():
    env = good_env()
    env.obstacles[0].shape = "triangle"
    check(env, "env.obstacles[0].shape", "known: box, circle, polygon")


def test_unknown_kind():
    env = good_env()
    env.kind = "literall"
    check(env, "env.kind", "did you mean 'literal'")


def test_start_inside_an_obstacle():
    env = good_env()
    env.start = PoseCfg(5.0, 5.0, 0.0)
    check(env, "env.start", "inside env.obstacles[0] ('b')")


def test_start_too_close_to_an_obstacle():
    env = good_env()
    env.start = PoseCfg(4.3, 5.0, 0.0)  # 0.2 m from the box
    check(env, "env.start", "at least robot.radius + robot.d_s = 0.25 + 0.1 = 0.35 m")


def test_goal_too_close_to_a_wall():
    env = good_env()
    env.goal = PointCfg(9.8, 8.5)
    check(env, "env.goal", "from the east wall")


def test_goal_outside_the_arena():
    env = good_env()
    env.goal = PointCfg(11.0, 8.5)
    check(env, "env.goal", "outside the arena")


def test_mover_speed_must_be_positive():
    env = good_env()
    env.dynamic_obstacles[0].speed = 0.0
    check(env, "env.dynamic_obstacles[0].speed", "positive")


def test_mover_radius_must_be_positive():
    env = good_env()
    env.dynamic_obstacles[0].radius = 0.0
    check(env, "env.dynamic_obstacles[0].radius", "positive")


def test_unknown_mode():
    env = good_env()
    env.dynamic_obstacles[0].mode = "bounce"
    check(env, "env.dynamic_obstacles[0].mode", "known: loop, ping_pong")


def test_mover_path_needs_a_point():
    env = good_env()
    env.dynamic_obstacles[0].path = []
    check(env, "env.dynamic_obstacles[0].path", "at least one")


def test_mover_must_stay_inside_the_arena():
    env = good_env()
    env.dynamic_obstacles[0].path = [[2.0, 8.0], [9.9, 2.0]]
    check(env, "env.dynamic_obstacles[0].path", "leaves the arena")


def test_mover_must_not_start_on_the_robot():
    env = good_env()
    env.dynamic_obstacles[0].path = [[1.8, 1.8], [8.0, 2.0]]
    check(env, "env.dynamic_obstacles[0].path", "from the robot's start")


def test_mover_must_not_jump_over_the_robot_in_a_tick():
    env = good_env()
    env.dynamic_obstacles[0].speed = 10.0
    check(env, "env.dynamic_obstacles[0].speed", "per tick")


def test_no_path_from_start_to_goal():
    env = good_env()
    env.obstacles.append(ObstacleCfg(shape="box", center=[6.0, 5.0], size=[0.5, 10.0]))
    check(env, "env", "no collision-free path from start to goal for a disk of radius r + d_s")


def test_key_prefix_names_where_the_block_sits():
    env = good_env()
    env.goal_tolerance = -1.0
    with pytest.raises(ConfigError) as info:
        validate_scene_config(env, R, D_S, D_M, DT, key_prefix="experiment.phases[1].env")
    assert info.value.key == "experiment.phases[1].env.goal_tolerance"


@pytest.mark.parametrize(
    ("index", "key"),
    [
        (0, "sim.dt"),
        (1, "robot.radius"),
        (2, "robot.speed"),
        (3, "robot.turn_rate_deg_s"),
        (4, "robot.d_s"),
        (5, "subtasks.d_m"),
    ],
)
def test_common_values_must_be_positive(index, key):
    args = [0.1, 0.25, 0.2, 180.0, 0.1, 0.9]
    args[index] = 0.0
    with pytest.raises(ConfigError) as info:
        validate_common(*args)
    assert info.value.key == key
    assert "must be a positive number" in info.value.message


def test_d_m_must_exceed_d_s():
    validate_common(0.1, 0.25, 0.2, 180.0, 0.1, 0.9)
    with pytest.raises(ConfigError) as info:
        validate_common(0.1, 0.25, 0.2, 180.0, 0.1, 0.05)
    assert str(info.value) == "subtasks.d_m: must be greater than robot.d_s (0.1); got 0.05"


def test_generated_movers_are_checked_against_the_start():
    def one_mover_on_the_start(cfg, walls_are_obstacles=True):
        scene = literal(cfg, walls_are_obstacles)
        scene.dynamic.append(DynamicObstacle(np.array([scene.start[:2]]), 0.2, 0.1))
        return scene

    SCENARIOS.register("test_mover_on_start", one_mover_on_the_start)
    try:
        env = good_env()
        env.kind = "test_mover_on_start"
        check(env, "env.params", "generated mover 0 starts 0 m from the robot's start")
    finally:
        SCENARIOS.unregister("test_mover_on_start")
