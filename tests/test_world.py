"""Scene geometry and mover timing (hcnm_lab.engine.world): the shape definitions
against shapely, the timed movers against hand-computed positions."""

import dataclasses
import math

import numpy as np
import pytest
import shapely
from scene_helpers import scene

from hcnm_lab.engine.world import SHAPES, DynamicObstacle, make_polygon
from hcnm_lab.schema import ObstacleCfg


def test_a_wall_is_a_flat_ended_mitred_buffer_of_its_polyline():
    wall = make_polygon("wall", points=[[1, 1], [4, 1], [4, 4]], thickness=0.4)
    line = shapely.LineString([(1, 1), (4, 1), (4, 4)])
    expected = line.buffer(0.2, cap_style="flat", join_style="mitre")
    assert shapely.symmetric_difference(wall, expected).area < 1e-12
    # An L of centre-line length 6 m, 0.4 m thick, square outer corner: 6 * 0.4 m^2;
    # the ends are cut at the end points, the outer corner reaches (4.2, 0.8).
    assert wall.area == pytest.approx(2.4, abs=1e-12)
    assert wall.bounds == pytest.approx((1.0, 0.8, 4.2, 4.0))


def test_a_polygon_with_a_hole():
    outer = [[2, 2], [8, 2], [8, 8], [2, 8]]
    hole = [[4, 4], [6, 4], [6, 6], [4, 6]]
    poly = make_polygon("polygon", vertices=outer, holes=[hole])
    assert poly.area == pytest.approx(36 - 4)
    assert len(poly.interiors) == 1
    assert not poly.contains(shapely.Point(5, 5)) and poly.contains(shapely.Point(3, 3))
    sc = scene(obstacles=[{"shape": "polygon", "vertices": outer, "holes": [hole]}])
    field = sc.field(0.35)
    assert len(field.segments) == 8  # sensing sees the hole's four edges too
    assert field.collides(5.0, 5.0) is False and field.collides(3.0, 3.0) is True


def test_the_old_shapes_build_as_before():
    box = make_polygon("box", center=[3, 2], size=[2, 1], angle_deg=90)
    assert box.bounds == pytest.approx((2.5, 1.0, 3.5, 3.0))
    circle = make_polygon("circle", center=[1, 1], radius=0.5)
    assert circle.equals(shapely.Point(1, 1).buffer(0.5, quad_segs=16))


def test_every_shape_key_is_an_obstacle_key():
    fields = {f.name for f in dataclasses.fields(ObstacleCfg)}
    for spec in SHAPES.values():
        assert set(spec.keys) | set(spec.optional) <= fields, spec.name


def test_make_polygon_names_the_missing_key_and_unknown_shapes():
    with pytest.raises(ValueError, match="^thickness: a wall needs points"):
        make_polygon("wall", points=[[0, 0], [1, 0]])
    with pytest.raises(ValueError, match="known: box, circle, polygon, wall"):
        make_polygon("star")


def mover(path, speed=0.5, mode="ping_pong", **kw):
    return DynamicObstacle(np.array(path, dtype=float), 0.2, speed, mode, **kw)


def at(m, *ticks, dt=0.1):
    pos, head = m.track(max(ticks), dt)
    return [tuple(np.round(pos[t], 9)) for t in ticks], [float(head[t]) for t in ticks]


def test_a_delayed_mover_waits_at_its_start():
    pos, _ = at(mover([[0, 0], [1, 0]], delay_s=1.0), 0, 5, 10, 14, 30)
    # 0.5 m/s from t = 1 s: 0.2 m at 1.4 s, the far end (1 m) at 3 s
    assert pos == [(0, 0), (0, 0), (0, 0), (0.2, 0), (1, 0)]


def test_a_phase_starts_the_mover_partway_round_its_cycle():
    # ping-pong over 1 m at 0.5 m/s: a 4 s cycle; phase 0.5 is the far end, going back
    pos, head = at(mover([[0, 0], [1, 0]], phase=0.5), 0, 10, 20)
    assert pos == [(1, 0), (0.5, 0), (0, 0)]
    assert math.cos(head[1]) == pytest.approx(-1.0)
    pos, _ = at(mover([[0, 0], [1, 0]], phase=0.25), 0, 5)
    assert pos == [(0.5, 0), (0.75, 0)]


def test_a_start_point_starts_the_mover_there():
    pos, _ = at(mover([[0, 0], [1, 0], [1, 1]], start_point=(1.0, 0.5)), 0, 5, 10)
    assert pos == [(1, 0.5), (1, 0.75), (1, 1)]
    with pytest.raises(ValueError, match="not on the path"):
        mover([[0, 0], [1, 0]], start_point=(0.5, 0.5)).track(1, 0.1)


def test_pauses_at_waypoints():
    # 1 m at 1 m/s, 2 s at the far end, 1 s back: a 4 s cycle
    m = mover([[0, 0], [1, 0]], speed=1.0, pauses=(0.0, 2.0))
    pos, head = at(m, 5, 10, 20, 30, 35, 40, 45)
    assert pos == [(0.5, 0), (1, 0), (1, 0), (1, 0), (0.5, 0), (0, 0), (0.5, 0)]
    assert math.cos(head[4]) == pytest.approx(-1.0) and math.cos(head[6]) == pytest.approx(1.0)


def test_a_speed_per_segment_both_ways():
    # 1 m at 1 m/s, then 1 m at 0.5 m/s; back the same: 6 s
    m = mover([[0, 0], [1, 0], [1, 1]], speeds=(1.0, 0.5))
    pos, head = at(m, 10, 20, 30, 40, 50, 55, 60)
    assert pos == [(1, 0), (1, 0.5), (1, 1), (1, 0.5), (1, 0), (0.5, 0), (0, 0)]
    assert head[3] == pytest.approx(-math.pi / 2)
    assert m.max_speed == 1.0


def test_a_loop_with_speeds_and_its_closing_segment():
    # 1 + 1 m at 1 m/s, then the closing sqrt(2) m at sqrt(2)/2 m/s: a 4 s lap
    m = mover([[0, 0], [1, 0], [1, 1]], mode="loop", speeds=(1.0, 1.0, math.sqrt(2) / 2))
    pos, head = at(m, 10, 20, 30, 40, 45)
    assert pos == [(1, 0), (1, 1), (0.5, 0.5), (0, 0), (0.5, 0)]
    assert head[2] == pytest.approx(-3 * math.pi / 4)


def test_the_timetable_agrees_with_the_uniform_track():
    for mode in ("ping_pong", "loop"):
        m = mover([[0, 0], [2, 0], [2, 1.5], [0.5, 3]], speed=0.3, mode=mode)
        assert m.uniform
        pos, head = m.track(500, 0.1)
        tpos, thead = m._timed_track(np.arange(501) * 0.1)
        np.testing.assert_allclose(tpos, pos, atol=1e-9)
        np.testing.assert_allclose(np.cos(thead), np.cos(head), atol=1e-9)


def test_a_one_point_mover_stands_still_with_any_timing():
    pos, _ = at(mover([[3, 3]], delay_s=1.0, pauses=(2.0,)), 0, 50)
    assert pos == [(3, 3), (3, 3)]
