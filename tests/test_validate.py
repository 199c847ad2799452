"""Config checks that types cannot express (hcnm_lab.config.validate)."""

from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf

from hcnm_lab.config.validate import validate_common, validate_scene_config
from hcnm_lab.core.errors import ConfigError
from hcnm_lab.core.registry import SCENARIOS
from hcnm_lab.core.schema import (
    DynamicObstacleCfg,
    EnvCfg,
    MoverBodyCfg,
    ObstacleCfg,
    PointCfg,
    PoseCfg,
)
from hcnm_lab.engine.scenarios import literal
from hcnm_lab.engine.world import DynamicObstacle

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
        dynamic_obstacles=[DynamicObstacleCfg(path=[[2.0, 8.0], [5.0, 8.0]], radius=0.25, name="m")],
    )


def check(env: EnvCfg, key: str, fragment: str) -> None:
    with pytest.raises(ConfigError) as info:
        validate_scene_config(env, R, D_S, D_M, DT)
    err = info.value
    assert err.key == key
    assert fragment in err.message
    assert "\n" not in str(err)
    assert str(err).startswith(f"{key}: ")


def test_good_env_passes_and_one_bad_value_does_not():
    """The check passes the good scene (no error, no warning) and fails it once one value
    is wrong: it is live, not a check that passes everything."""
    assert validate_scene_config(good_env(), R, D_S, D_M, DT) == []
    env = good_env()
    env.arena = [10.0, 0.0]
    with pytest.raises(ConfigError):
        validate_scene_config(env, R, D_S, D_M, DT)


@pytest.mark.parametrize("name", PAPER_SCENES)
def test_paper_scenes_pass(name):
    """Each paper scene passes; moved so its start sits inside its first obstacle, it
    does not."""
    assert validate_scene_config(load_env(name), R, D_S, D_M, DT) == []  # no warning either
    env = load_env(name)
    ob = env.obstacles[0]
    inside = ob.center or np.mean(ob.vertices or ob.points, axis=0)  # its middle
    env.start.x, env.start.y = float(inside[0]), float(inside[1])
    with pytest.raises(ConfigError):
        validate_scene_config(env, R, D_S, D_M, DT)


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


# -- new shapes ------------------------------------------------------------------------
def test_a_wall_needs_two_points_and_a_positive_thickness():
    env = good_env()
    env.obstacles[0] = ObstacleCfg(shape="wall", points=[[5.0, 4.0]], thickness=0.2)
    check(env, "env.obstacles[0].points", "at least 2 [x, y] points; got 1")
    env.obstacles[0] = ObstacleCfg(shape="wall", points=[[5.0, 4.0], [5.0, 6.0]], thickness=0.0)
    check(env, "env.obstacles[0].thickness", "positive")
    env.obstacles[0] = ObstacleCfg(shape="wall", points=[[5.0, 4.0], [5.0, 6.0]])
    check(env, "env.obstacles[0].thickness", "missing")
    env.obstacles[0] = ObstacleCfg(shape="wall", points=[[5.0, 4.0], [5.0, 6.0]], thickness=0.2)
    validate_scene_config(env, R, D_S, D_M, DT)


def test_polygon_holes_must_be_rings_inside_the_shell():
    env = good_env()
    env.obstacles[2] = ObstacleCfg(shape="polygon", vertices=[[6, 1], [9, 1], [9, 4], [6, 4]],
                                   holes=[[[7, 2], [8, 2]]])
    check(env, "env.obstacles[2].holes[0]", "at least 3 [x, y] vertices; got 2")
    env.obstacles[2].holes = [[[1, 1], [2, 1], [2, 2]]]
    check(env, "env.obstacles[2].holes", "Hole lies outside shell")
    env.obstacles[2].holes = [[[7, 2], [8, 2], [8, 3], [7, 3]]]
    validate_scene_config(env, R, D_S, D_M, DT)


def test_a_key_the_shape_does_not_take():
    env = good_env()
    env.obstacles[0].radius = 0.5
    check(env, "env.obstacles[0].radius", "a box takes no radius; its keys: center, size, angle_deg")


# -- mover options ---------------------------------------------------------------------
@pytest.mark.parametrize(("field", "value", "key", "fragment"), [
    ("speeds", [0.2, 0.3], "speeds", "needs 1 values (one speed per path segment)"),
    ("speeds", [-0.2], "speeds[0]", "positive"),
    ("speeds", [10.0], "speeds", "per tick"),
    ("pauses", [1.0], "pauses", "needs 2 values (one pause in seconds per waypoint)"),
    ("pauses", [1.0, -1.0], "pauses[1]", ">= 0 seconds"),
    ("delay_s", -1.0, "delay_s", ">= 0"),
    ("phase", 1.0, "phase", "[0, 1)"),
    ("start_point", [3.0, 9.0], "start_point", "1 m off the path"),
])
def test_bad_mover_timing(field, value, key, fragment):
    env = good_env()
    setattr(env.dynamic_obstacles[0], field, value)
    check(env, f"env.dynamic_obstacles[0].{key}", fragment)


def test_phase_or_start_point_not_both():
    env = good_env()
    env.dynamic_obstacles[0].phase = 0.5
    env.dynamic_obstacles[0].start_point = [3.0, 8.0]
    check(env, "env.dynamic_obstacles[0].start_point", "not both")


def test_good_mover_timing_passes():
    env = good_env()
    d = env.dynamic_obstacles[0]
    d.speeds, d.pauses, d.delay_s, d.start_point = [0.3], [1.0, 2.0], 4.0, [3.0, 8.0]
    assert validate_scene_config(env, R, D_S, D_M, DT) == []


def test_a_mover_starting_on_the_robot_by_its_phase():
    env = good_env()
    env.dynamic_obstacles[0].path = [[4.0, 1.5], [1.5, 1.5], [1.5, 4.0]]
    validate_scene_config(env, R, D_S, D_M, DT)
    env.dynamic_obstacles[0].phase = 0.25  # halfway along 5 m out of a 10 m cycle
    check(env, "env.dynamic_obstacles[0].path", "starts 0 m from the robot's start")


# -- movers against the scene ------------------------------------------------------------
def test_a_mover_must_not_run_through_a_static_obstacle():
    env = good_env()
    env.dynamic_obstacles[0].path = [[2.0, 5.0], [8.0, 5.0]]
    check(env, "env.dynamic_obstacles[0].path",
          "mover 'm' (radius 0.25 m) runs through obstacles[0] ('b') at (")


def test_a_parked_mover_on_the_goal():
    env = good_env()
    env.dynamic_obstacles[0].path = [[8.5, 7.9]]
    check(env, "env.dynamic_obstacles[0].path", "stands 0.6 m from the goal (8.5, 8.5)")


def test_a_mover_passing_over_the_goal_warns():
    env = good_env()
    env.dynamic_obstacles[0].path = [[8.5, 6.0], [8.5, 9.5]]
    (w,) = validate_scene_config(env, R, D_S, D_M, DT)
    assert w.key == "env.dynamic_obstacles[0].path"
    assert "mover 'm' passes 0 m from the goal (at (8.5, 8.5))" in w.message
    assert "\n" not in str(w)


def corridor_env(*movers) -> EnvCfg:
    """A 1.4 m wide corridor (y 4.3..5.7) through a wall across x = 5."""
    return EnvCfg(
        name="t", arena=[10.0, 10.0], start=PoseCfg(1.5, 5.0, 0.0), goal=PointCfg(8.5, 5.0),
        obstacles=[ObstacleCfg(shape="wall", points=[[5.0, 0.0], [5.0, 4.3]], thickness=0.4),
                   ObstacleCfg(shape="wall", points=[[5.0, 5.7], [5.0, 10.0]], thickness=0.4)],
        dynamic_obstacles=list(movers),
    )


def test_a_parked_mover_blocking_the_only_corridor():
    env = corridor_env(DynamicObstacleCfg(path=[[5.0, 5.0]], radius=0.3, name="plug"))
    check(env, "env.dynamic_obstacles[0]",
          "parked mover 'plug' at (5, 5) cuts every path from start to goal")


def test_two_parked_movers_blocking_together_are_both_named():
    env = corridor_env(DynamicObstacleCfg(path=[[5.0, 4.75]], radius=0.2, name="a"),
                       DynamicObstacleCfg(path=[[5.0, 5.25]], radius=0.2, name="b"))
    check(env, "env.dynamic_obstacles[0]", "parked mover 'a', mover 'b' at (5, 4.75)")


def test_a_mover_sweeping_the_only_corridor_warns():
    assert validate_scene_config(corridor_env(), R, D_S, D_M, DT) == []
    env = corridor_env(DynamicObstacleCfg(path=[[5.0, 4.8], [5.0, 5.2]], radius=0.3,
                                          name="door"))
    (w,) = validate_scene_config(env, R, D_S, D_M, DT)
    assert str(w) == ("env.dynamic_obstacles[0]: every path from start to goal crosses the "
                      "sweep of mover 'door': the robot can pass only between its passes")


# -- narrow gaps -------------------------------------------------------------------------
def gap_env(gap: float, y: float = 5.0) -> EnvCfg:
    """Two boxes on x = 5 with a gap of ``gap`` m centred at ``y``; round their ends."""
    lo, hi = y - gap / 2, y + gap / 2
    return EnvCfg(
        name="t", arena=[10.0, 10.0], start=PoseCfg(1.5, 5.0, 0.0), goal=PointCfg(8.5, 5.0),
        obstacles=[
            ObstacleCfg(shape="box", center=[5.0, (lo + lo - 2.5) / 2], size=[0.4, 2.5], name="a"),
            ObstacleCfg(shape="box", center=[5.0, (hi + hi + 2.5) / 2], size=[0.4, 2.5], name="b"),
        ],
    )


def test_a_gap_too_narrow_for_the_body_on_the_way_warns():
    (w,) = validate_scene_config(gap_env(0.5), R, D_S, D_M, DT)
    assert str(w) == (
        "env.obstacles[0]: gap of 0.5 m between obstacles[0] ('a') and obstacles[1] ('b') "
        "at (5.2, 5), near the way to the goal, is narrower than 2 * (r + d_s) = 0.7 m: the "
        "body cannot pass; widen it or close it")


@pytest.mark.parametrize("gap", [0.8, 0.1])
def test_passable_or_closed_gaps_do_not_warn(gap):
    # 0.8 m: passable (> 0.7 m); 0.1 m: closed (narrower than the body's radius)
    assert validate_scene_config(gap_env(gap), R, D_S, D_M, DT) == []


def test_a_narrow_gap_far_from_the_way_does_not_warn():
    env = gap_env(0.5)
    # a: y 5.25..7.75, b: y 8.25..10 (on the north wall); the way runs below a, 3 m off
    env.obstacles[0].center, env.obstacles[0].size = [5.0, 6.5], [0.4, 2.5]
    env.obstacles[1].center, env.obstacles[1].size = [5.0, 9.125], [0.4, 1.75]
    assert validate_scene_config(env, R, D_S, D_M, DT) == []


def test_the_fish_pond_gaps_are_passable_and_the_old_one_warned():
    pond = OmegaConf.load(Path(__file__).resolve().parents[1] / "plugins" / "hcnm-lab-fish"
                          / "src" / "hcnm_lab_fish" / "conf" / "env" / "fishpond.yaml")
    env = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(EnvCfg), pond))
    fish = (0.05, 0.05)  # radius, d_s of conf/experiment/fish.yaml
    assert validate_scene_config(env, *fish[:1], fish[1], D_M, DT) == []
    env.obstacles[3].center, env.obstacles[3].size = [0.85, 1.65], [0.1, 0.7]  # before
    (w,) = validate_scene_config(env, fish[0], fish[1], D_M, DT)
    assert "gap of 0.17 m between obstacles[2] ('left_rock') and obstacles[3] ('goal_screen')" \
        in w.message and "0.2 m" in w.message


# -- mover bodies ------------------------------------------------------------------------
def body_env(body: dict | None, **mover) -> EnvCfg:
    """good_env with its mover a polygon body (``body`` as MoverBodyCfg keys)."""
    env = good_env()
    d = env.dynamic_obstacles[0]
    d.radius, d.body = None, None if body is None else MoverBodyCfg(**body)
    for k, v in mover.items():
        setattr(d, k, v)
    return env


BAR = {"shape": "box", "size": [1.2, 0.2]}


def test_a_polygon_or_box_body_passes():
    assert validate_scene_config(body_env(BAR), R, D_S, D_M, DT) == []
    L = [[-0.4, -0.3], [0.4, -0.3], [0.4, -0.05], [-0.15, -0.05], [-0.15, 0.4], [-0.4, 0.4]]
    assert validate_scene_config(body_env({"vertices": L, "rotate": False}), R, D_S, D_M,
                                 DT) == []


def test_a_mover_is_a_disk_or_a_body_not_both_nor_neither():
    env = body_env(BAR, radius=0.25)
    check(env, "env.dynamic_obstacles[0].body",
          "a mover is a disk (radius) or a body, not both; got radius 0.25 and a box body")
    check(body_env(None), "env.dynamic_obstacles[0].radius",
          "missing; a mover needs radius (a disk, in metres, e.g. 0.25) or body")


@pytest.mark.parametrize(("body", "key", "fragment"), [
    ({"shape": "disk"}, "shape", "unknown shape 'disk'; known: box, polygon"),
    ({"vertices": [[0, 0], [1, 0]]}, "vertices", "needs at least 3 [x, y] vertices; got 2"),
    ({"vertices": [[0, 0], [1, 1], [1, 0], [0, 1]]}, "vertices", "Self-intersection"),
    ({"vertices": [[0, 0], [1, "a"], [0, 1]]}, "vertices[1]", "pair of numbers"),
    ({"vertices": [[0, 0], [1, 0], [0, 1]], "size": [1, 1]}, "size",
     "a polygon takes no size; its keys: vertices"),
    ({"shape": "box"}, "size", "missing; it must be [width, height] in positive metres"),
    ({"shape": "box", "size": [0.5, 0.0]}, "size", "width and height must be positive"),
    ({"shape": "box", "size": [0.5, 0.2], "center": [1]}, "center", "pair of numbers"),
    ({"shape": "box", "size": [0.5, 0.2], "vertices": [[0, 0], [1, 0], [0, 1]]},
     "vertices", "a box takes no vertices; its keys: size, center, angle_deg"),
])
def test_bad_body_keys(body, key, fragment):
    check(body_env(body), f"env.dynamic_obstacles[0].body.{key}", fragment)


def test_a_body_turned_or_not_along_its_path_past_an_obstacle():
    # north along x = 6, 0.5 m east of box 'b' (x 4.5..5.5): the 1.2 m bar turned with
    # its heading lies along its path, 0.1 m to either side; keeping its axes it lies
    # east-west, 0.6 m to either side, into the box
    path = [[6.0, 3.0], [6.0, 7.0]]
    assert validate_scene_config(body_env(BAR, path=path), R, D_S, D_M, DT) == []
    check(body_env({**BAR, "rotate": False}, path=path), "env.dynamic_obstacles[0].path",
          "mover 'm' (its body) runs through obstacles[0] ('b') at (")


def test_a_body_off_its_reference_point_runs_through_an_obstacle():
    # east along y = 6.5, 1 m over 'b' (x 4.5..5.5, y 4.5..5.5), the bar centred 1 m to
    # its right (south): y 5.4..5.6, 0.1 m into the box
    off = {**BAR, "center": [0.0, -1.0]}
    check(body_env(off, path=[[3.0, 6.5], [7.0, 6.5]]), "env.dynamic_obstacles[0].path",
          "mover 'm' (its body) runs through obstacles[0] ('b') at (5, 5.45); keep its body "
          "clear of it")


def test_a_body_leaving_the_arena():
    check(body_env(BAR, path=[[2.0, 9.95], [5.0, 9.95]]), "env.dynamic_obstacles[0].path",
          "its body leaves the arena along this path; keep it inside the walls")


def test_a_body_starting_on_the_robot():
    # keeping its axes, the bar's west end (0.6 m from its reference point at (2.1, 1.5))
    # is on the start (1.5, 1.5)
    check(body_env({**BAR, "rotate": False}, path=[[2.1, 1.5], [2.1, 4.0]]),
          "env.dynamic_obstacles[0].path",
          "its body starts 0 m from the robot's start; it must be at least r + d_s = 0.35 m away")


def test_a_body_stepping_over_the_robot_in_a_tick():
    check(body_env(BAR, speed=4.0), "env.dynamic_obstacles[0].speed",
          "moves 0.4 m per tick (dt = 0.1 s), not less than r + d_s = 0.35 m")


def test_a_parked_body_on_the_goal_and_one_passing_over_it():
    # parked at (8.5, 8.1), heading 0: the bar spans y 8.0..8.2, 0.3 m below the goal
    check(body_env(BAR, path=[[8.5, 8.1]]), "env.dynamic_obstacles[0].path",
          "mover 'm' stands 0.3 m from the goal (8.5, 8.5), less than r + d_s = 0.35 m: the "
          "goal can never be reached")
    (w,) = validate_scene_config(body_env(BAR, path=[[8.5, 6.0], [8.5, 9.0]]), R, D_S, D_M, DT)
    assert str(w) == ("env.dynamic_obstacles[0].path: mover 'm' passes 0 m from the goal "
                      "(at (8.5, 8.5)), less than r + d_s = 0.35 m: the goal is blocked while "
                      "it passes")


def test_a_parked_body_blocking_the_only_corridor():
    # the 1.4 m corridor (y 4.3..5.7) through the wall at x 4.8..5.2: a 0.4 x 1.2 box in
    # it leaves 0.1 m either side
    env = corridor_env(DynamicObstacleCfg(path=[[5.0, 5.0]], name="plug",
                                          body=MoverBodyCfg(shape="box", size=[0.4, 1.2])))
    check(env, "env.dynamic_obstacles[0]",
          "parked mover 'plug' at (5, 5) cuts every path from start to goal")
    # parked west of the wall, beside the corridor's mouth: the way stays open
    env.dynamic_obstacles[0].path = [[4.4, 3.6]]
    assert validate_scene_config(env, R, D_S, D_M, DT) == []


def test_a_body_sweeping_the_only_corridor_warns():
    env = corridor_env(DynamicObstacleCfg(path=[[5.0, 4.8], [5.0, 5.2]], name="door",
                                          body=MoverBodyCfg(shape="box", size=[0.5, 0.3])))
    (w,) = validate_scene_config(env, R, D_S, D_M, DT)
    assert str(w) == ("env.dynamic_obstacles[0]: every path from start to goal crosses the "
                      "sweep of mover 'door': the robot can pass only between its passes")
