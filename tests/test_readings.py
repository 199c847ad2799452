"""Readings of what the paper leaves open (docs/choices.md), each one override away: the
scene's scale (``+env.scale``) and lambda with a mover (``learner.mover_cooling``). Each
test holds the reading to its rule, worked by hand."""

from __future__ import annotations

import math

import pytest
import shapely

from hcnm_lab.config.assemble import assemble
from hcnm_lab.config.settings import typed
from hcnm_lab.core.errors import ConfigError
from hcnm_lab.core.schema import EnvCfg, SubtasksCfg
from hcnm_lab.engine.scenarios import build_scene, scaled
from hcnm_lab.testing import conf_block

SCENE = {
    "name": "s", "arena": [10.0, 6.0], "start": {"x": 1.0, "y": 2.0, "heading_deg": 30.0},
    "goal": {"x": 9.0, "y": 5.0}, "goal_tolerance": 0.15,
    "obstacles": [
        {"shape": "box", "center": [4.0, 3.0], "size": [1.0, 2.0], "angle_deg": 10.0},
        {"shape": "circle", "center": [6.0, 1.0], "radius": 0.5},
        {"shape": "wall", "points": [[7.0, 0.0], [7.0, 2.0]], "thickness": 0.2},
        {"shape": "polygon", "vertices": [[2.0, 4.0], [3.0, 4.0], [2.5, 5.0]],
         "holes": [[[2.4, 4.2], [2.6, 4.2], [2.5, 4.4]]]},
    ],
    "dynamic_obstacles": [
        {"path": [[5.0, 5.0], [8.0, 5.0]], "radius": 0.3, "speed": 0.25,
         "pauses": [1.0, 2.0], "delay_s": 3.0, "start_point": [6.0, 5.0]},
        {"path": [[1.0, 5.5], [3.0, 5.5]], "speed": 0.1,
         "body": {"shape": "box", "center": [0.0, 0.0], "size": [0.4, 0.2], "angle_deg": 5.0}},
    ],
}


def test_a_scaled_scene_has_every_length_multiplied_and_nothing_else():
    env = typed(EnvCfg, {**SCENE, "scale": 0.5}, "env")
    s = scaled(env)
    assert s.scale == 1.0 and s.arena == [5.0, 3.0]
    assert (s.start.x, s.start.y, s.start.heading_deg) == (0.5, 1.0, 30.0)
    assert (s.goal.x, s.goal.y, s.goal_tolerance) == (4.5, 2.5, 0.15)  # the robot's tolerance
    box, circle, wall, poly = s.obstacles
    assert (box.center, box.size, box.angle_deg) == ([2.0, 1.5], [0.5, 1.0], 10.0)
    assert (circle.center, circle.radius) == ([3.0, 0.5], 0.25)
    assert (wall.points, wall.thickness) == ([[3.5, 0.0], [3.5, 1.0]], 0.1)
    assert poly.vertices == [[1.0, 2.0], [1.5, 2.0], [1.25, 2.5]]
    assert poly.holes == [[[1.2, 2.1], [1.3, 2.1], [1.25, 2.2]]]
    disk, body = s.dynamic_obstacles
    assert (disk.path, disk.radius, disk.start_point) == ([[2.5, 2.5], [4.0, 2.5]], 0.15,
                                                          [3.0, 2.5])
    assert (disk.speed, disk.pauses, disk.delay_s) == (0.25, [1.0, 2.0], 3.0)  # times stay
    assert (body.body.size, body.body.angle_deg, body.speed) == ([0.2, 0.1], 5.0, 0.1)
    assert scaled(typed(EnvCfg, SCENE, "env")) == typed(EnvCfg, SCENE, "env")  # 1: as it is


def test_the_built_scene_is_the_scene_shrunk_about_the_origin():
    """Every area by k^2 and every bound by k, at k = 0.6: the geometry the engine, the
    sensor and the planner see, not only the config."""
    k = 0.6
    whole = build_scene(typed(EnvCfg, SCENE, "env"))
    small = build_scene(typed(EnvCfg, {**SCENE, "scale": k}, "env"))
    assert (small.width, small.height) == pytest.approx((6.0, 3.6))
    for a, b in zip(whole.obstacles, small.obstacles, strict=True):
        assert b.area == pytest.approx(a.area * k * k)
        assert b.bounds == pytest.approx(tuple(x * k for x in a.bounds))
    shrunk = shapely.affinity.scale(shapely.union_all(whole.obstacles), k, k, origin=(0, 0))
    assert shapely.union_all(small.obstacles).symmetric_difference(shrunk).area < 1e-9
    assert small.start[:2] == pytest.approx((0.6, 1.2)) and small.start[2] == whole.start[2]


def test_a_scale_must_be_positive_and_only_a_literal_scene_scales():
    with pytest.raises(ConfigError, match=r"^env.scale: must be a positive number; got -1"):
        scaled(typed(EnvCfg, {**SCENE, "scale": -1.0}, "env"))
    field = typed(EnvCfg, {**SCENE, "kind": "random_field", "scale": 0.5}, "env")
    with pytest.raises(ConfigError, match="^env.scale: only a literal scene can be scaled"):
        scaled(field)


def test_the_paper_scenes_at_half_size_leave_the_robot_no_way_through():
    """The robot is not scaled: at half size every gap the static scene's robot can use
    (1.2 m or more) is 0.6 m, narrower than the 0.7 m its inflated disk needs, and the
    run is refused before it starts; at 0.6 the way is open again."""
    with pytest.raises(ConfigError, match="no collision-free path from start to goal"):
        assemble(["env=static", "+env.scale=0.5", "tracking=none"], path_ratio=False)
    s, w = assemble(["env=static", "+env.scale=0.6", "tracking=none"])
    assert math.isfinite(w.shortest_path) and (w.engine.scene.width, s.env.scale) == (6.0, 0.6)


def test_lambda_with_a_mover_is_the_papers_only_where_a_mover_is():
    """``learner.mover_cooling=0.95``: HCNM and the single CNM cool at 0.95 in a scene
    with a mover and at their own lambda elsewhere; null (the default) keeps their own
    everywhere."""
    def cooling(*ov: str) -> float:
        return assemble([*ov, "tracking=none"], path_ratio=False)[1].learner.params.cooling

    for learner in ("hcnm", "cnm"):
        own = cooling("env=static", f"learner={learner}")
        assert cooling("env=static", f"learner={learner}", "learner.mover_cooling=0.95") == own
        assert cooling("env=dynamic", f"learner={learner}") == own
        for scene in ("dynamic", "mixed"):
            assert cooling(f"env={scene}", f"learner={learner}",
                           "learner.mover_cooling=0.95") == 0.95
    with pytest.raises(ConfigError, match="learner.mover_cooling"):
        assemble(["env=dynamic", "learner.mover_cooling=1.5", "tracking=none"])


def test_sides_reaching_behind_see_what_is_behind_the_robot():
    """``subtasks.side_deg=180``: the left and right sectors reach round to the back, for
    static obstacles and (``mover_side_deg`` unset) movers; 90 (the default) sees neither
    behind."""
    import numpy as np
    from scene_helpers import scene

    from hcnm_lab.sensing.sensor import Sensor

    b = math.radians(135)  # behind-left of a robot at (3, 3) heading east
    post = {"shape": "circle", "center": [3.0 + 0.9 * math.cos(b), 3.0 + 0.9 * math.sin(b)],
            "radius": 0.2}  # its edge 0.7 m from the centre, 0.45 m from the body
    sc = scene(obstacles=[post], dynamic_obstacles=[
        {"path": [[0.5, 0.5], [0.5, 1.5]], "radius": 0.25, "speed": 0.2}])
    b2 = math.radians(-135)  # a mover behind-right, its centre 0.8 m away
    pos = np.array([[3.0 + 0.8 * math.cos(b2), 3.0 + 0.8 * math.sin(b2)]])
    side = Sensor(sc, 0.25).read(3.0, 3.0, 0.0, pos, np.zeros(1))
    behind = Sensor(sc, 0.25, side_deg=180.0).read(3.0, 3.0, 0.0, pos, np.zeros(1))
    assert side.static == (2.0, 2.0, 2.0) and side.dynamic == (2.0, 2.0, 2.0)
    assert behind.static[0] == pytest.approx(0.45) and behind.static[1:] == (2.0, 2.0)
    assert behind.dynamic[2] == pytest.approx(0.3) and behind.dynamic[:2] == (2.0, 2.0)


def test_eq21_by_the_least_sector_grades_all_three_alike():
    """``subtasks.sectors=min``: Eq. 21 as written, N for all three sectors when the least
    of their distances is within the threshold (static and, Eq. 22, movers), else F;
    ``per_sector`` (the default) grades each by its own."""
    from hcnm_lab.sensing.sensor import Readings
    from hcnm_lab.sensing.states import StateSpace

    def features(sectors: str, static, dynamic) -> tuple:
        cfg = conf_block(SubtasksCfg, "subtasks", "subtasks=signed", sectors=sectors,
                         d_near_static=0.6, d_near_dynamic=1.2)
        f = StateSpace(cfg).features(Readings(static, dynamic, 3.0, 0.0, None))
        return tuple(f[k] for k in ("s_l", "s_f", "s_r", "d_l", "d_f", "d_r"))

    near_left = ((0.5, 2.0, 2.0), (2.0, 2.0, 1.1))
    assert features("per_sector", *near_left) == (1, 0, 0, 0, 0, 1)
    assert features("min", *near_left) == (1, 1, 1, 1, 1, 1)
    far = ((0.61, 2.0, 0.7), (1.3, 2.0, 2.0))
    assert features("min", *far) == features("per_sector", *far) == (0, 0, 0, 0, 0, 0)
    with pytest.raises(ConfigError, match="subtasks.sectors"):
        conf_block(SubtasksCfg, "subtasks", "subtasks=signed", sectors="mean")
