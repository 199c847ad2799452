"""Sensing against hand-computed cases, and against shapely as a reference."""

import math

import numpy as np
import pytest
import shapely
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st
from scene_helpers import scene

from hcnm_lab.core.schema import RobotCfg
from hcnm_lab.engine.robots import DiskRobot
from hcnm_lab.engine.sim import Engine
from hcnm_lab.sensing.sensor import Sensor, wrap_angle
from hcnm_lab.testing import conf_block

NONE = np.zeros((0, 2))
BOX_AHEAD = {"shape": "box", "center": [4.0, 1.0], "size": [1.0, 1.0]}


def read(sc, x, y, heading, movers=NONE, heads=None, r=0.25, rng=2.0):
    s = Sensor(sc, r, sensor_range=rng)
    return s.read(x, y, heading, movers, np.zeros(len(movers)) if heads is None else heads)


def test_obstacle_dead_ahead_reads_in_front_sector_only():
    sc = scene(obstacles=[BOX_AHEAD])
    r = read(sc, 2.0, 1.0, 0.0)
    # Box face at x = 3.5: centre distance 1.5, body clearance 1.25.
    assert r.static[1] == pytest.approx(1.25)
    # The nearest corners (3.5, 1 +- 0.5) lie at bearings of +-18.4 deg: no part of the
    # box is in a side sector (30..90 deg).
    assert r.static[0] == 2.0 and r.static[2] == 2.0


def test_obstacle_to_the_left():
    sc = scene(obstacles=[{"shape": "box", "center": [2.0, 3.0], "size": [1.0, 1.0]}])
    r = read(sc, 2.0, 1.0, 0.0)  # box straight to the left (bearing 90 deg)
    assert r.static[0] == pytest.approx(1.5 - 0.25)
    assert r.static[1] == 2.0
    assert r.static[2] == 2.0


def test_obstacle_to_the_right_when_heading_north():
    sc = scene(obstacles=[BOX_AHEAD])
    r = read(sc, 2.0, 1.0, math.pi / 2)  # heading +y: the box is at -90 deg
    assert r.static[2] == pytest.approx(1.25)
    assert r.static[0] == 2.0


def test_obstacle_beyond_range_reads_as_range():
    sc = scene(obstacles=[{"shape": "box", "center": [6.0, 1.0], "size": [1.0, 1.0]}])
    r = read(sc, 2.0, 1.0, 0.0)  # face at 5.5: clearance 3.25 > 2
    assert r.static == (2.0, 2.0, 2.0)


def test_obstacle_behind_is_not_seen():
    sc = scene(obstacles=[{"shape": "box", "center": [0.5, 1.0], "size": [0.4, 0.4]}])
    r = read(sc, 2.0, 1.0, 0.0)
    assert r.static == (2.0, 2.0, 2.0)


def test_walls_count_as_static_obstacles_when_asked():
    sc = scene(walls=True)
    r = read(sc, 9.0, 5.0, 0.0)  # wall x = 10 dead ahead
    assert r.static[1] == pytest.approx(1.0 - 0.25)


def test_dynamic_disk_sectors_and_theta_d():
    sc = scene(dynamic_obstacles=[{"path": [[4.0, 1.0], [4.0, 5.0]], "radius": 0.25,
                                   "speed": 0.2}])
    r = read(sc, 2.0, 1.0, 0.0, np.array([[4.0, 1.0]]), np.array([math.pi / 2]))
    assert r.dynamic[1] == pytest.approx(2.0 - 0.25 - 0.25)
    assert r.dynamic[0] == 2.0 and r.dynamic[2] == 2.0
    assert r.static == (2.0, 2.0, 2.0)
    assert r.theta_d == pytest.approx(math.pi / 2)


def test_disk_straddling_a_sector_boundary_is_seen_on_the_ray():
    sc = scene(dynamic_obstacles=[{"path": [[3, 3], [3, 4]], "radius": 0.5, "speed": 0.1}])
    # Centre at bearing 45 deg (left sector), 0.5 m disk reaches into the front sector.
    c = np.array([[2.0 + 1.0, 1.0 + 1.0]])
    r = read(sc, 2.0, 1.0, 0.0, c)
    assert r.dynamic[0] == pytest.approx(math.sqrt(2) - 0.5 - 0.25)
    # On the 30 deg ray: proj = |c| cos 15, perp = |c| sin 15.
    d = math.sqrt(2)
    proj, perp = d * math.cos(math.radians(15)), d * math.sin(math.radians(15))
    assert r.dynamic[1] == pytest.approx(proj - math.sqrt(0.25 - perp**2) - 0.25)


def test_theta_is_target_bearing_relative_to_heading():
    sc = scene()
    r = read(sc, 1.0, 1.0, 0.0)
    assert r.theta == pytest.approx(math.pi / 4)
    assert r.d_target == pytest.approx(8 * math.sqrt(2))
    assert wrap_angle(3 * math.pi) == pytest.approx(math.pi)
    assert wrap_angle(-math.pi) == pytest.approx(math.pi)


def test_the_kernels_wrap_angle_is_pythons_bit_for_bit():
    """The sensor kernel wraps theta and theta_d itself: the same floats as
    :func:`wrap_angle`, including the ends of (-pi, pi] and far multiples."""
    from hcnm_lab.sensing.kernels import wrap_angle as compiled

    rng = np.random.default_rng(7)
    angles = np.concatenate([rng.uniform(-4 * math.pi, 4 * math.pi, 20_000),
                             rng.uniform(-1e4, 1e4, 2_000),
                             [0.0, -0.0, math.pi, -math.pi, 2 * math.pi, 3 * math.pi,
                              -3 * math.pi, math.nextafter(math.pi, 4),
                              math.nextafter(-math.pi, -4), 1e-300]])
    got = [compiled(a) for a in angles.tolist()]
    want = [wrap_angle(a) for a in angles.tolist()]
    assert got == want


def test_reading_the_engines_tracks_at_a_row_is_reading_the_movers_there():
    """What a decision reads (the movers' tracks at the engine's row, theta and theta_d
    from the kernel) is :meth:`Sensor.read` of the movers' positions at that tick, cpa
    included, at ticks where a mover is in range and where none is."""
    sc = scene(dynamic_obstacles=[{"path": [[5, 1], [5, 9]], "radius": 0.25},
                                  {"path": [[1, 5], [9, 5]], "radius": 0.3, "speeds": [0.3]}])
    eng = Engine(sc, DiskRobot(conf_block(RobotCfg, "robot"), 0.1), 0.1, 60.0)
    s = Sensor(sc, 0.25, sensor_range=3.0, robot_speed=0.2, course_horizon_s=5.0)
    eng.reset()
    seen = set()
    for until in (1, 50, 120, 200, 333, 599, 600):
        eng.env.run(until=until)
        pos, head, speed = eng.movers()
        for x, y, h in ((4.0, 4.0, 0.3), (2.0, 6.5, -2.0), (8.5, 1.0, 3.0)):
            want = s.read(x, y, h, pos, head, None, speed)
            got = s.read_row(x, y, h, eng.row(), eng.tracks,
                             None, eng.dyn_speed)
            assert got == want
            seen.add(got.theta_d is None)
    assert seen == {True, False}  # both cases were read


def _reference(sc, x, y, heading, r, rng):
    """Sector clearance by shapely: intersect each wedge with the obstacles."""
    out = []
    for lo, hi in [(30, 90), (-30, 30), (-90, -30)]:
        angs = np.radians(np.linspace(lo, hi, 64)) + heading
        far = 50.0
        wedge = shapely.Polygon([(x, y)] + [(x + far * math.cos(a), y + far * math.sin(a))
                                            for a in angs])
        part = shapely.intersection(sc.obstacle_union, wedge)
        d = shapely.distance(shapely.Point(x, y), part) if not part.is_empty else math.inf
        out.append(min(d - r, rng))
    return tuple(out)


@pytest.mark.slow
@settings(max_examples=60, deadline=None)
@given(x=st.floats(0.5, 9.5), y=st.floats(0.5, 9.5), h=st.floats(-math.pi, math.pi))
@example(x=1.5, y=8.0, h=-math.pi)  # an obstacle point on the right sector's edge
def test_sectors_match_shapely_reference(x, y, h):
    sc = scene(obstacles=[
        {"shape": "box", "center": [4, 4], "size": [1.5, 0.7], "angle_deg": 30},
        {"shape": "circle", "center": [6.5, 6.0], "radius": 0.8},
        {"shape": "polygon", "vertices": [[2, 7], [3.5, 8.5], [1.5, 9]]},
    ])
    assume(not shapely.contains_xy(sc.obstacle_union, x, y))  # a pose outside obstacles
    got = read(sc, x, y, h, rng=3.0).static
    # The reference wedge is a 64-gon: its chord error is below 1e-3 at these ranges. An
    # obstacle point exactly on a sector's edge (hypothesis finds them: x=1.5, y=8.0,
    # h=-pi) may count in either sector, so a turn of 1e-7 rad either way may decide.
    wants = [_reference(sc, x, y, h + dh, 0.25, 3.0) for dh in (0.0, -1e-7, 1e-7)]
    assert any(got == pytest.approx(w, abs=2e-3) for w in wants), (got, wants)


MOVER = [{"path": [[0.5, 0.5], [0.5, 1.5]], "radius": 0.25, "speed": 0.2}]


def test_mover_behind_is_seen_only_with_mover_side_deg_180():
    sc = scene(dynamic_obstacles=MOVER)
    b = math.radians(135)  # behind-left, centre 0.8 m away: clearance 0.3
    pos = np.array([[3.0 + 0.8 * math.cos(b), 3.0 + 0.8 * math.sin(b)]])
    paper = Sensor(sc, 0.25).read(3.0, 3.0, 0.0, pos, np.zeros(1))
    rear = Sensor(sc, 0.25, mover_side_deg=180.0).read(3.0, 3.0, 0.0, pos, np.zeros(1))
    assert paper.dynamic == (2.0, 2.0, 2.0)
    assert rear.dynamic[0] == pytest.approx(0.3) and rear.dynamic[1:] == (2.0, 2.0)
    # Static sectors keep side_deg.
    assert rear.static == paper.static


def test_cpa_head_on_and_parallel():
    sc = scene(dynamic_obstacles=MOVER)
    s = Sensor(sc, 0.25, robot_speed=0.2, course_horizon_s=5.0)
    # Head-on along the x axis, 1.5 m apart: they would meet (clearance 0 - 0.5 < 0).
    head_on = s.read(2.0, 1.0, 0.0, np.array([[3.5, 1.0]]), np.array([math.pi]))
    assert head_on.cpa == pytest.approx(-0.5)
    # Side by side 1 m apart, same heading and speed: the clearance stays 0.5.
    parallel = s.read(2.0, 1.0, 0.0, np.array([[2.0, 2.0]]), np.array([0.0]))
    assert parallel.cpa == pytest.approx(0.5)
    # Moving apart: the closest approach is now.
    apart = s.read(2.0, 1.0, 0.0, np.array([[3.5, 1.0]]), np.array([0.0]))
    assert apart.cpa == pytest.approx(1.0)
    assert Sensor(sc, 0.25).read(2.0, 1.0, 0.0, np.array([[9.0, 9.0]]), np.zeros(1)).cpa is None


# -- polygon movers ----------------------------------------------------------------------
L_BODY = {"shape": "polygon", "rotate": True,
          "vertices": [[-0.4, -0.3], [0.4, -0.3], [0.4, -0.05], [-0.15, -0.05], [-0.15, 0.4],
                       [-0.4, 0.4]]}
BOX_BODY = {"shape": "box", "size": [0.6, 0.2]}


def _mover_reference(bodies, x, y, heading, r, rng, side=90):
    """Mover sector clearances by shapely: each wedge against the bodies' union."""
    out = []
    for lo, hi in [(30, side), (-30, 30), (-side, -30)]:
        angs = np.radians(np.linspace(lo, hi, 64)) + heading
        wedge = shapely.Polygon([(x, y)] + [(x + 50 * math.cos(a), y + 50 * math.sin(a))
                                            for a in angs])
        part = shapely.intersection(shapely.union_all(bodies), wedge)
        d = shapely.distance(shapely.Point(x, y), part) if not part.is_empty else math.inf
        out.append(min(d - r, rng))
    return tuple(out)


@settings(max_examples=80, deadline=None)
@given(x=st.floats(0.5, 9.5), y=st.floats(0.5, 9.5), h=st.floats(-math.pi, math.pi),
       hb=st.floats(-math.pi, math.pi), side=st.sampled_from([90.0, 180.0]))
# a sector's edge grazing the disk mover: the engine's 64-gon of the disk read 2.5 mm far
@pytest.mark.slow
@example(x=4.828125, y=8.0546875, h=0.0, hb=0.0, side=90.0)
def test_polygon_mover_sectors_match_shapely(x, y, h, hb, side):
    sc = scene(dynamic_obstacles=[
        {"path": [[4, 4], [4, 5]], "body": L_BODY},
        {"path": [[6, 5], [7, 5]], "body": {**BOX_BODY, "rotate": False}},
        {"path": [[5, 7], [5, 8]], "radius": 0.4}])
    pos, heads = np.array([[4.0, 4.5], [6.5, 5.0], [5.0, 7.5]]), np.array([hb, hb, hb])
    bodies = [m.body_at(*p, hd) for m, p, hd in zip(sc.dynamic, pos, heads, strict=True)]
    # the disk as a fine polygon: a chord of the engine's 64-gon, met by a sector's edge
    # at a grazing angle, lies millimetres behind the circle the sensor reads exactly
    bodies[2] = shapely.Point(5.0, 7.5).buffer(0.4, quad_segs=512)
    got = Sensor(sc, 0.25, sensor_range=3.0, mover_side_deg=side).read(x, y, h, pos, heads)
    if shapely.union_all(bodies).contains(shapely.Point(x, y)):
        assert got.dynamic == (-0.25, -0.25, -0.25)  # inside a body: touching everywhere
        return
    # the reference's disk and wedge are 64-gons (chord errors below 2e-3 here); a point
    # on a sector's edge may count on either side
    wants = [_mover_reference(bodies, x, y, h + dh, 0.25, 3.0, side) for dh in (0, -1e-7, 1e-7)]
    assert any(got.dynamic == pytest.approx(w, abs=2e-3) for w in wants), (got.dynamic, wants)
    # the nearest mover (any bearing) is in range when its body's clearance is
    clear = [b.distance(shapely.Point(x, y)) - 0.25 for b in bodies[:2]]
    clear.append(math.hypot(x - 5.0, y - 7.5) - 0.4 - 0.25)
    if abs(min(clear) - 3.0) > 1e-9:
        assert (got.theta_d is not None) == (min(clear) < 3.0)


def test_a_turned_box_ahead_reads_from_its_nearest_face():
    sc = scene(dynamic_obstacles=[{"path": [[4, 1], [4, 5]], "body": BOX_BODY}])
    # heading north, the box's long side runs north-south: its west face is at x = 3.9
    r = read(sc, 2.0, 1.0, 0.0, np.array([[4.0, 1.0]]), np.array([math.pi / 2]))
    assert r.dynamic[1] == pytest.approx(3.9 - 2.0 - 0.25)
    r = read(sc, 2.0, 1.0, 0.0, np.array([[4.0, 1.0]]), np.array([0.0]))
    assert r.dynamic[1] == pytest.approx(3.7 - 2.0 - 0.25)
    assert r.dynamic[0] == r.dynamic[2] == 2.0


def test_cpa_of_a_polygon_body():
    sc = scene(dynamic_obstacles=[{"path": [[0.5, 0.5], [0.5, 1.5]], "body": BOX_BODY}])
    s = Sensor(sc, 0.25, robot_speed=0.2, course_horizon_s=5.0)
    # head-on: the box (x 3.2..3.8) and the robot close at 0.4 m/s over 1.2 m: they meet
    head_on = s.read(2.0, 1.0, 0.0, np.array([[3.5, 1.0]]), np.array([math.pi]))
    assert head_on.cpa == pytest.approx(-0.25)
    # side by side, same velocity: the box's near side (y 1.9) stays 0.9 m off
    parallel = s.read(2.0, 1.0, 0.0, np.array([[2.0, 2.0]]), np.array([0.0]))
    assert parallel.cpa == pytest.approx(0.9 - 0.25)
    # the robot 1 m behind it, the box 0.3 m/s ahead of it: the closest is now, 0.7 m
    behind = s.read(2.0, 1.0, 0.0, np.array([[3.0, 1.0]]), np.array([0.0]), None,
                    np.array([0.5]))
    assert behind.cpa == pytest.approx(0.7 - 0.25)


def test_cpa_uses_the_movers_speed_now_not_its_nominal_speed():
    """A timed mover going north along x = 5: 2 m at 0.1 m/s, then on at 0.4 m/s. At
    t = 22.5 s it is at (5, 4) at 0.4 m/s; the robot at (2, 6) heads east at 0.2 m/s:
    relative position (3, -2), velocity (-0.2, 0.4); the closest approach falls past the
    5 s horizon, at (2, 0): clearance 2 - 0.25 - 0.25 = 1.5. At the nominal 0.2 m/s it
    would be sqrt(5) - 0.5."""
    sc = scene(dynamic_obstacles=[{"path": [[5, 1], [5, 3], [5, 9]], "radius": 0.25,
                                   "speeds": [0.1, 0.4]}])
    eng = Engine(sc, DiskRobot(conf_block(RobotCfg, "robot"), 0.1), 0.1, 60.0)
    eng.reset()
    eng.env.run(until=225)
    pos, head, speed = eng.movers()
    assert tuple(np.round(pos[0], 9)) == (5.0, 4.0) and float(speed[0]) == 0.4
    s = Sensor(sc, 0.25, sensor_range=4.0, robot_speed=0.2, course_horizon_s=5.0)
    assert s.read(2.0, 6.0, 0.0, pos, head, None, speed).cpa == pytest.approx(1.5)
    assert s.read(2.0, 6.0, 0.0, pos, head).cpa == pytest.approx(math.sqrt(5) - 0.5)
    # while it pauses or waits out a delay it stands: a speed of 0
    parked = scene(dynamic_obstacles=[{"path": [[5, 4], [5, 9]], "radius": 0.25,
                                       "delay_s": 30.0}])
    eng = Engine(parked, DiskRobot(conf_block(RobotCfg, "robot"), 0.1), 0.1, 60.0)
    eng.reset()
    eng.env.run(until=100)
    pos, head, speed = eng.movers()
    assert float(speed[0]) == 0.0
    # standing at (5, 4) while the robot goes 1 m east in the 5 s: closest at (3, 6)
    # (moving north at its nominal 0.2 m/s, it would come to sqrt(5) - 0.5)
    still = Sensor(parked, 0.25, sensor_range=4.0).read(2.0, 6.0, 0.0, pos, head, None, speed)
    assert still.cpa == pytest.approx(math.sqrt(8) - 0.5)


def test_a_large_scenes_cell_candidates_read_as_every_edge_and_the_exact_query_do(
        monkeypatch):
    """With an STRtree (the scaled scene), the edges asked once per cell give the same
    readings as every edge and as the exact query round the point: the sector kernel
    skips the far edges itself."""
    from hcnm_lab.config.assemble import assemble

    _, w = assemble(["env=scaled"], record=False, path_ratio=False)
    s, f, sc = w.sensor, w.sensor.field, w.engine.scene
    assert f.tree is not None
    rng = np.random.default_rng(3)
    n = 300
    poses = np.column_stack([rng.uniform(0, sc.width, n), rng.uniform(0, sc.height, n),
                             rng.uniform(-math.pi, math.pi, n)])
    pos, heads = w.engine.dyn_pos[0], w.engine.dyn_head[0]
    cached = [s.read(x, y, h, pos, heads) for x, y, h in poses]
    assert len(f._candidates) > 1

    def exact(x, y, reach):
        return f.segments[f.tree.query(shapely.box(x - reach, y - reach, x + reach,
                                                   y + reach))]

    for candidates in (exact, lambda x, y, reach: f.segments):
        monkeypatch.setattr(f, "candidate_segments", candidates)
        assert [s.read(x, y, h, pos, heads) for x, y, h in poses] == cached
