"""Scene geometry and mover timing (hcnm_lab.engine.world): the shape definitions
against shapely, the timed movers against hand-computed positions."""

import dataclasses
import math

import numpy as np
import pytest
import shapely
from scene_helpers import scene

from hcnm_lab.core.schema import MoverBodyCfg, ObstacleCfg
from hcnm_lab.engine.world import BODY_SHAPES, SHAPES, DynamicObstacle, make_body, make_polygon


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
        tpos, thead, _ = m._timed_track(np.arange(501) * 0.1)
        np.testing.assert_allclose(tpos, pos, atol=1e-9)
        np.testing.assert_allclose(np.cos(thead), np.cos(head), atol=1e-9)


def test_a_one_point_mover_stands_still_with_any_timing():
    pos, _ = at(mover([[3, 3]], delay_s=1.0, pauses=(2.0,)), 0, 50)
    assert pos == [(3, 3), (3, 3)]


def test_a_one_point_mover_and_a_delay_have_speed_zero():
    parked = mover([[3, 3]])
    assert not parked.motion(5, 0.1)[2].any()
    uniform = mover([[0, 0], [1, 0]], speed=0.3)
    assert (uniform.motion(50, 0.1)[2] == 0.3).all()


def test_a_timed_mover_moves_at_its_segments_speeds():
    # 1 s delay; 1 m at 1 m/s (t 1..2), 2 s pause at (1, 0), 1 m at 0.5 m/s (4..6), back
    # at 0.5 m/s (6..8) with no pause at (1, 1), 2 s at (1, 0) again (8..10), then 1 m at
    # 1 m/s (10..11)
    m = mover([[0, 0], [1, 0], [1, 1]], speeds=(1.0, 0.5), pauses=(0.0, 2.0, 0.0),
              delay_s=1.0)
    pos, head, speed = m.motion(110, 0.1)
    ticks = [5, 15, 30, 50, 70, 85, 105]
    assert [float(speed[t]) for t in ticks] == [0.0, 1.0, 0.0, 0.5, 0.5, 0.0, 1.0]
    assert [tuple(np.round(pos[t], 9)) for t in ticks] == [
        (0, 0), (0.5, 0), (1, 0), (1, 0.5), (1, 0.5), (1, 0), (0.5, 0)]
    assert head[50] == pytest.approx(math.pi / 2) and head[70] == pytest.approx(-math.pi / 2)


# -- polygon bodies ----------------------------------------------------------------------
def body_mover(path, body, rotate=True, **kw):
    return DynamicObstacle(np.array(path, dtype=float), 0.0, kw.pop("speed", 0.5),
                           body=body, rotate=rotate, **kw)


def test_body_shapes_in_the_movers_frame():
    box = make_body("box", size=[0.6, 0.2])
    assert sorted(map(tuple, box)) == [(-0.3, -0.1), (-0.3, 0.1), (0.3, -0.1), (0.3, 0.1)]
    turned = make_body("box", size=[0.6, 0.2], center=[0.5, 0.0], angle_deg=90)
    assert shapely.Polygon(turned).bounds == pytest.approx((0.4, -0.3, 0.6, 0.3))
    tri = make_body("polygon", vertices=[[0, 0], [1, 0], [0, 1]])
    assert tri.tolist() == [[0, 0], [1, 0], [0, 1]]
    fields = {f.name for f in dataclasses.fields(MoverBodyCfg)}
    for spec in BODY_SHAPES.values():
        assert set(spec.keys) | set(spec.optional) <= fields, spec.name


def test_a_body_turns_with_its_heading_unless_told_not_to():
    box = make_body("box", size=[0.6, 0.2])
    turning, fixed = body_mover([[1, 2]], box), body_mover([[1, 2]], box, rotate=False)
    assert shapely.Polygon(turning.outline_at(1, 2, math.pi / 2)).bounds == pytest.approx(
        (0.9, 1.7, 1.1, 2.3))
    assert shapely.Polygon(fixed.outline_at(1, 2, math.pi / 2)).bounds == pytest.approx(
        (0.7, 1.9, 1.3, 2.1))
    # k poses at once: (k, n, 2), pose by pose the same as one at a time
    xs, ys, hs = np.array([1.0, 3.0]), np.array([2.0, 4.0]), np.array([0.3, -2.0])
    many = turning.outline_at(xs, ys, hs)
    assert many.shape == (2, 4, 2)
    np.testing.assert_array_equal(many[1], turning.outline_at(3.0, 4.0, -2.0))
    assert turning.extent == pytest.approx(math.hypot(0.3, 0.1))
    assert mover([[0, 0]]).outline_at(0, 0, 0) is None and mover([[0, 0]]).extent == 0.2


def test_a_box_swept_along_a_straight_path():
    # 0.6 x 0.2 from (1, 1) to (3, 1) and back: a 2.6 x 0.2 strip (turned or not: the
    # way back is the box turned by 180 degrees)
    box = make_body("box", size=[0.6, 0.2])
    for rotate in (True, False):
        place, pad = body_mover([[1, 1], [3, 1]], box, rotate).place()
        assert pad == 0.0
        assert shapely.symmetric_difference(place, shapely.box(0.7, 0.9, 3.3, 1.1)).area \
            < 1e-12
    disk = mover([[1, 1], [3, 1]])
    assert disk.place() == (shapely.LineString([(1, 1), (3, 1)]), 0.2)


@pytest.mark.parametrize(("mode", "rotate"), [("ping_pong", True), ("loop", True),
                                              ("ping_pong", False)])
@pytest.mark.slow
def test_a_polygon_body_sweeps_what_its_track_covers(mode, rotate):
    """The swept body (place) against shapely's union of the body at 0.5 mm steps of
    its track: it covers every one, and they leave almost none of it uncovered."""
    L = np.array([[-0.4, -0.3], [0.4, -0.3], [0.4, -0.05], [-0.15, -0.05], [-0.15, 0.4],
                  [-0.4, 0.4]])
    m = body_mover([[1, 1], [3, 1.5], [2.5, 3]], L, rotate, mode=mode, speed=0.5,
                   pauses=(1.0, 0.0, 0.5))
    place, _ = m.place()
    period = m.timetable()[0][-1]
    pos, head = m.track(int(period / 0.001) + 1, 0.001)
    samples = shapely.union_all(shapely.polygons(m.outline_at(pos[:, 0], pos[:, 1], head)))
    assert place.buffer(1e-9).covers(samples)
    assert shapely.difference(place, samples).area < 2e-3 * place.area


def test_where_a_body_starts():
    box = make_body("box", size=[0.6, 0.2])
    m = body_mover([[0, 0], [2, 0], [2, 2]], box, start_point=(2.0, 1.0))
    assert m.start_pose() == pytest.approx((2.0, 1.0, math.pi / 2))
    body, pad = m.start_place()
    assert pad == 0.0 and body.bounds == pytest.approx((1.9, 0.7, 2.1, 1.3))
    disk = mover([[0, 0], [2, 0]], phase=0.25)
    assert disk.start_place()[0].equals(shapely.Point(1, 0)) and disk.start_place()[1] == 0.2


def _walk(seed: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """A robot-like path in a 10 m x 10 m scene: 0.02 m steps, turning, with a jump back
    now and then (a collision's recovery, whose ticks the clearance leaves out)."""
    rng = np.random.default_rng(seed)
    x, y, h = np.empty(n), np.empty(n), rng.uniform(0, 2 * math.pi)
    x[0], y[0] = rng.uniform(1, 9, 2)
    for i in range(1, n):
        h += rng.normal(0, 0.2)
        step = rng.uniform(0, 0.02) if rng.random() > 0.01 else rng.uniform(0.2, 1.0)
        x[i] = min(max(x[i - 1] + step * math.cos(h), 0.3), 9.7)
        y[i] = min(max(y[i - 1] + step * math.sin(h), 0.3), 9.7)
    return x, y


@pytest.mark.parametrize("env", ["static", "mixed", "utrap"])
def test_the_least_distances_are_exact_below_the_cap_and_at_the_minimum(env):
    # least_distances measures a few points exactly and bounds the rest; whatever it
    # skips, every value below the cap is the exact float, the others are no more than
    # the exact ones and at least the cap, and the least is the full minimum.
    from hcnm_lab.config.assemble import assemble
    from hcnm_lab.engine.sim import least_distances

    _, w = assemble([f"env={env}"])
    geom = w.engine.scene.obstacle_union
    for seed in range(20):
        x, y = _walk(seed, int(np.random.default_rng(seed).integers(1, 3000)))
        exact = shapely.distance(geom, shapely.points(x, y)) - 0.25
        full = float(exact.min())
        for cap in (0.0, 0.25, 0.5):
            got = least_distances(geom, x, y, 0.25, cap)
            assert float(got.min()) == full
            below = exact < cap
            assert np.array_equal(got[below], exact[below])
            assert (got[~below] >= cap - 1e-9).all() and (got <= exact + 1e-12).all()
        # a least value known elsewhere (another obstacle's): with it, the minimum is full
        for known in (full - 1.0, full, full + 0.05):
            got = least_distances(geom, x, y, 0.25, 0.0, known)
            assert min(known, float(got.min())) == min(known, full)
