"""Shortest collision-free paths on the visibility graph (hcnm_lab.planning)."""

import math

import numpy as np
import pytest

from hcnm_lab.engine.world import Scene, make_polygon
from hcnm_lab.planning import path_exists, shortest_path, shortest_path_length

INFLATE = 0.35  # robot radius 0.25 + d_s 0.1


def scene(obstacles=(), start=(2.0, 5.0), goal=(8.0, 5.0)) -> Scene:
    return Scene("t", 10.0, 10.0, (*start, 0.0), goal, 0.15, list(obstacles))


def test_empty_arena_is_the_straight_line():
    sc = scene(start=(1.0, 1.0), goal=(9.0, 5.0))
    assert shortest_path_length(sc, INFLATE) == pytest.approx(math.hypot(8.0, 4.0), abs=1e-12)
    assert path_exists(sc, INFLATE)
    assert shortest_path(sc, INFLATE).tolist() == [[1.0, 1.0], [9.0, 5.0]]


def test_box_in_the_way_matches_the_hand_computed_detour():
    # Box x 4.5..5.5, y 4..6 on the line y = 5. The path wraps the inflated top corners,
    # circles of radius r around (4.5, 6) and (5.5, 6): tangent, arc, 1 m along the top,
    # arc, tangent (symmetric).
    sc = scene([make_polygon("box", center=[5.0, 5.0], size=[1.0, 2.0])])
    r = INFLATE
    dist = math.hypot(2.5, 1.0)
    tangent = math.sqrt(dist**2 - r**2)
    arc = r * (math.atan2(1.0, 2.5) + math.asin(r / dist))
    expected = 2 * (tangent + arc) + 1.0
    length = shortest_path_length(sc, INFLATE)
    assert length > 6.0
    assert length == pytest.approx(expected, abs=1e-3)
    path = shortest_path(sc, INFLATE)
    assert path[0].tolist() == [2.0, 5.0] and path[-1].tolist() == [8.0, 5.0]
    assert np.all(np.abs(path[1:-1, 1] - 5.0) > 1.0)  # bends only at the corners


def wall_of_circles() -> list:
    # Circles of radius 0.3 every metre at x = 5: 0.4 m gaps, 0.2 m to the walls.
    return [make_polygon("circle", center=[5.0, 0.5 + k], radius=0.3) for k in range(10)]


def test_wall_of_obstacles_blocks_the_robot():
    sc = scene(wall_of_circles())
    assert not path_exists(sc, INFLATE)
    assert shortest_path_length(sc, INFLATE) == math.inf
    assert shortest_path(sc, INFLATE) is None


def test_a_thinner_body_fits_through_the_same_wall():
    sc = scene(wall_of_circles())
    assert path_exists(sc, 0.1)
    assert shortest_path_length(sc, 0.1) == pytest.approx(6.0)  # through the gap at y = 5
    assert shortest_path_length(sc, INFLATE) == math.inf  # cached per inflate


def test_start_inside_an_obstacle_has_no_path():
    sc = scene([make_polygon("circle", center=[2.0, 5.0], radius=0.5)])
    assert not path_exists(sc, INFLATE)
    assert shortest_path_length(sc, INFLATE) == math.inf


def test_result_is_cached_and_the_cache_is_not_shared_out(monkeypatch):
    """The path is solved once per scene and inflation (a second call does not solve
    again), and callers get a copy they may change."""
    import hcnm_lab.planning as planning

    sc = scene([make_polygon("box", center=[5.0, 5.0], size=[1.0, 2.0])])
    solved = []
    real = planning._solve
    monkeypatch.setattr(planning, "_solve", lambda *a: solved.append(a) or real(*a))
    first = shortest_path(sc, INFLATE)
    first[:] = 0.0  # callers get a copy
    assert shortest_path(sc, INFLATE)[0].tolist() == [2.0, 5.0]
    length = shortest_path_length(sc, INFLATE)
    assert len(solved) == 1  # three calls, one solve
    shortest_path(sc, INFLATE + 0.1)
    assert len(solved) == 2  # another inflation is solved for itself
    assert shortest_path_length(sc, INFLATE) == length


def test_a_run_measures_its_scene_once_per_body_in_a_process(cfg_for):
    """build_world keeps a scene's shortest path per scene content and body: a second
    job of the same scene gets the length measured afresh for it, another body its own."""
    from hcnm_lab.config.build import build_world
    from hcnm_lab.config.settings import settings_from
    from hcnm_lab.engine.scenarios import build_scene

    a = build_world(settings_from(cfg_for("env=static", "seed=1")))
    b = build_world(settings_from(cfg_for("env=static", "seed=2")))
    s = settings_from(cfg_for("env=static", "robot.radius=0.2"))
    c = build_world(s)
    fresh = shortest_path_length(build_scene(s.env, s.subtasks.walls_are_obstacles),
                                 0.2 + s.robot.d_s)
    assert a.shortest_path == b.shortest_path
    assert c.shortest_path == fresh != a.shortest_path
