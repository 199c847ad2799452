"""The engine: ticks, motion, collisions and recovery, movers, arrival, determinism.

Every test runs on both engines (``sim.engine``): the event engine and the per-tick
reference."""

import math

import numpy as np
import pytest
import shapely
from scene_helpers import scene

from hcnm_lab.core.schema import RobotCfg
from hcnm_lab.engine.robots import Command, DiskRobot
from hcnm_lab.engine.sim import ENGINES, Engine
from hcnm_lab.engine.world import DynamicObstacle
from hcnm_lab.testing import conf_block

MODE = {"engine": "events"}


@pytest.fixture(autouse=True, params=ENGINES)
def both_engines(request):
    """Run the test on each engine."""
    MODE["engine"] = request.param
    yield request.param
    MODE["engine"] = "events"


def engine(sc, **kw):
    return Engine(sc, DiskRobot(conf_block(RobotCfg, "robot"), 0.1), 0.1, kw.pop("limit", 300.0),
                  engine=MODE["engine"], **kw)


def run_commands(eng, cmds):
    """Execute commands in order; returns the outcomes."""
    outs = []

    def agent():
        for c in cmds:
            out = yield eng.execute(c)
            outs.append(out)
            if out.arrived or out.timed_out:
                return

    env = eng.reset()
    env.run(until=env.process(agent()))
    return outs


def test_ticks_are_integers_and_advance_takes_exact_ticks():
    eng = engine(scene())
    (out,) = run_commands(eng, [Command(0.0, 0.1)])
    # 0.1 m at 0.02 m per tick is 5 ticks, not 6 (five float steps leave ~1e-17).
    assert out.ticks == 5 and eng.tick == 5
    assert eng.sim_time == pytest.approx(0.5)
    assert eng.state.x == pytest.approx(1.1)


def test_turn_then_advance():
    eng = engine(scene())
    (out,) = run_commands(eng, [Command(math.radians(20), 0.1)])
    # 20 deg at 18 deg per tick: 2 ticks, then 5 advancing.
    assert out.ticks == 7
    assert eng.state.heading == pytest.approx(math.radians(20))
    assert eng.state.x == pytest.approx(1 + 0.1 * math.cos(math.radians(20)))
    assert eng.robot.command_ticks(Command(math.radians(20), 0.1)) == 7


def test_stand_still_waits_without_moving():
    eng = engine(scene())
    (out,) = run_commands(eng, [Command(0.0, 0.0, 5)])
    assert out.ticks == 5 and (eng.state.x, eng.state.y) == (1.0, 1.0)


def test_collision_restores_position_keeps_heading_and_counts():
    sc = scene(obstacles=[{"shape": "box", "center": [1.8, 1.0], "size": [0.4, 2.0]}])
    eng = engine(sc)
    # Face x = 1.6: the body touches d_s at centre x = 1.25. Turn 10 deg then advance.
    (out,) = run_commands(eng, [Command(math.radians(10), 0.5)])
    assert out.collided and out.obstacle == "static"
    assert (eng.state.x, eng.state.y) == (1.0, 1.0)
    assert eng.state.heading == pytest.approx(math.radians(10))
    assert eng.collisions == 1
    traj = eng.trajectory()
    assert traj[:, 5].sum() == 1  # the collision tick is flagged
    assert traj[-2, 1] > 1.23  # it had advanced to within a step of contact (x = 1.25)
    outs = run_commands(eng, [Command(math.radians(90), 0.2)])  # away from the box
    assert not outs[0].collided


def test_stop_leaves_the_robot_at_its_last_free_pose_and_end_ends_the_round_there():
    """The same advance into the box: ``stop`` keeps the pose of the tick before contact
    (x = 1.0 + 12 steps of 0.02 m x cos 10 deg, heading kept) and the behaviours go on;
    ``end`` leaves it where it touched and ends the round (``Outcome.ended``)."""
    sc = scene(obstacles=[{"shape": "box", "center": [1.8, 1.0], "size": [0.4, 2.0]}])
    cmd = Command(math.radians(10), 0.5)
    stop = engine(sc, recovery="stop")
    (out,) = run_commands(stop, [cmd])
    traj = stop.trajectory()
    free = traj[traj[:, 5] == 0][-1]  # the last tick free of contact
    assert out.collided and not out.ended and not stop.ended
    assert (stop.state.x, stop.state.y) == (free[1], free[2])
    assert stop.state.x == pytest.approx(1.0 + 0.02 * (out.ticks - 2) * math.cos(math.radians(10)))
    assert stop.state.heading == pytest.approx(math.radians(10))
    assert traj[-1, 1:3].tolist() == [free[1], free[2]]  # the collision row: where it stays
    assert not run_commands(stop, [Command(math.radians(90), 0.2)])[0].collided
    end = engine(sc, recovery="end")
    (out,) = run_commands(end, [cmd])
    traj = end.trajectory()
    assert out.collided and out.ended and end.ended and end.collisions == 1
    assert end.state.x > free[1] and 1.25 - 0.021 < end.state.x < 1.25 + 0.021  # at contact
    assert (traj[-1, 1], traj[-1, 5]) == (end.state.x, 1.0)


def test_a_round_ends_at_the_first_contact_with_recovery_end(cfg_for):
    from hcnm_lab.config.assemble import assemble
    from hcnm_lab.runner import play_round

    w = assemble(cfg=cfg_for("env=mixed", "learner=hcnm", "seed=3", "sim.recovery=end"),
                 path_ratio=False)[1]
    rec = play_round(w).records
    assert rec["round/collisions"] == 1 and rec["round/success"] == 0
    assert rec["round/sim_time_s"] < 300  # not the time limit: the contact ended it


def test_wall_collision():
    eng = engine(scene(start={"x": 0.5, "y": 5, "heading_deg": 180}))
    (out,) = run_commands(eng, [Command(0.0, 0.2)])
    assert out.collided  # x - 0.25 < 0.1 once x < 0.35


def test_dynamic_obstacle_moves_uniformly_and_reverses():
    d = DynamicObstacle(np.array([[0.0, 0.0], [1.0, 0.0]]), 0.2, 0.5, "ping_pong")
    pos, head = d.track(40, 0.1)
    assert pos[10] == pytest.approx([0.5, 0.0])  # 1 s at 0.5 m/s
    assert pos[20] == pytest.approx([1.0, 0.0])
    assert pos[30] == pytest.approx([0.5, 0.0])  # coming back
    assert head[5] == pytest.approx(0.0) and math.cos(head[25]) == pytest.approx(-1.0)
    loop = DynamicObstacle(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]), 0.2, 1.0, "loop")
    p, _ = loop.track(50, 0.1)
    total = 1 + 1 + math.sqrt(2)
    k = int(round(total / 0.1))  # back at the start after one lap
    assert p[k] == pytest.approx([0.0, 0.0], abs=0.1)
    assert p[15] == pytest.approx([1.0, 0.5])


@pytest.mark.parametrize(("recovery", "ticks", "collisions"),
                         [("restore", 25, 12), ("wait_clear", 37, 1)])
def test_mover_hits_a_waiting_robot(recovery, ticks, collisions):
    sc = scene(start={"x": 5, "y": 5, "heading_deg": 0},
               dynamic_obstacles=[{"path": [[5, 8.05], [5, 2]], "radius": 0.25, "speed": 1.0}])
    eng = engine(sc, recovery=recovery)
    outs = run_commands(eng, [Command(0.0, 0.0, 100)] + [Command(0.0, 0.0, 1)] * 20)
    assert outs[0].collided and outs[0].obstacle == "dynamic"
    # Contact once the centres are closer than 0.25 + 0.25 + 0.1 = 0.6 m: the mover must
    # travel more than 2.45 m at 0.1 m per tick, so tick 25 (not 24). It overlaps the
    # robot up to tick 36: ``restore`` ends each behaviour of those 12 ticks as another
    # collision; ``wait_clear`` waits them out, counts one and is free at tick 37.
    assert outs[0].ticks == ticks
    assert eng.collisions == collisions
    assert all(not o.collided for o in outs[collisions:])


def test_arrival_ends_the_round():
    sc = scene(start={"x": 1, "y": 1, "heading_deg": 0}, goal={"x": 1.5, "y": 1})
    eng = engine(sc)
    outs = run_commands(eng, [Command(0.0, 0.2)] * 5)
    # Within 0.15 m once x >= 1.35: 0.2 m (10 ticks), then 8 more ticks of the second.
    assert outs[-1].arrived and len(outs) == 2 and outs[-1].ticks == 8
    assert eng.arrived


def test_time_limit_ends_the_round():
    eng = engine(scene(), limit=1.0)
    outs = run_commands(eng, [Command(0.0, 0.0, 4)] * 10)
    assert outs[-1].timed_out and eng.tick == 10


def test_same_commands_same_trajectory_and_min_clearance():
    sc = scene(obstacles=[{"shape": "circle", "center": [3, 3], "radius": 0.5}],
               dynamic_obstacles=[{"path": [[1, 4], [6, 4]], "radius": 0.3, "speed": 0.3}])
    rng = np.random.default_rng(1)
    cmds = [Command(math.radians(float(rng.choice([-20, 0, 20]))), 0.1) for _ in range(200)]
    a = engine(sc)
    run_commands(a, cmds)
    b = engine(sc)
    run_commands(b, cmds)
    np.testing.assert_array_equal(a.trajectory(), b.trajectory())
    assert a.min_clearance() == b.min_clearance() >= 0.1 - 1e-9


@pytest.mark.parametrize(("rotate", "tick", "face"), [(True, 123, 4.8), (False, 108, 4.5)])
def test_a_polygon_mover_is_hit_at_its_body(rotate, tick, face):
    # A 1.0 x 0.4 box creeping north from (5, 5): turned with its heading, its long side
    # runs north-south and its west face is at x = 4.8; keeping its axes, at x = 4.5.
    # The robot drives east from (2, 5) at 0.02 m per tick and touches it once its centre
    # is closer than r + d_s = 0.35 m: past 4.45 at tick 123 (4.46), or past 4.15 at tick
    # 108 (4.16). The mover moves 0.001 m per tick: its body still spans y = 5.
    sc = scene(start={"x": 2, "y": 5, "heading_deg": 0},
               dynamic_obstacles=[{"path": [[5, 5], [5, 9]], "speed": 0.01,
                                   "body": {"shape": "box", "size": [1.0, 0.4],
                                            "rotate": rotate}}])
    eng = engine(sc)
    (out,) = run_commands(eng, [Command(0.0, 3.0)])
    assert out.collided and out.obstacle == "dynamic" and out.ticks == tick
    # nearest before the hit: the tick before, 0.02 m short; clearance from the body
    assert eng.min_clearance() == pytest.approx(face - (2 + 0.02 * (tick - 1)) - 0.25, abs=1e-9)


def test_the_clearances_are_each_ticks_distance_to_the_nearest_thing_exact_below_the_cap():
    # every tick's clearance measured point by point (a static box, a disk mover, walls
    # where they count):
    # the engine's is the same float below the cap and at the least tick, and never more
    # than the true one; collision ticks are left out
    sc = scene(obstacles=[{"shape": "box", "center": [3.5, 4.5], "size": [2.0, 0.4]}],
               dynamic_obstacles=[{"path": [[1, 2], [6, 2]], "radius": 0.3, "speed": 0.3}])
    rng = np.random.default_rng(4)
    cmds = [Command(math.radians(float(rng.choice([-30, 0, 30]))), 0.2) for _ in range(300)]
    eng = engine(sc)
    run_commands(eng, cmds)
    tr = eng.trajectory()
    free = tr[tr[:, 5] == 0]
    x, y, ticks = free[:, 1], free[:, 2], free[:, 0].astype(int)
    r = eng.robot.body_radius
    walls = (np.minimum.reduce([x, y, sc.width - x, sc.height - y]) - r
             if sc.walls_are_obstacles else np.full(len(x), np.inf))
    box = shapely.distance(sc.obstacle_union, shapely.points(x, y)) - r
    mover = np.hypot(eng.dyn_x[ticks, 0] - x, eng.dyn_y[ticks, 0] - y) - 0.3 - r
    true = np.minimum.reduce([walls, box, mover])
    assert (tr[:, 5] == 1).any() and (true < 0.25).any()  # the walk comes near and touches
    for cap in (0.0, 0.25, 0.5):
        got = eng.clearances(cap)
        assert len(got) == len(free) and float(got.min()) == float(true.min())
        below = true < cap
        np.testing.assert_array_equal(got[below], true[below])
        assert (got[~below] >= cap - 1e-9).all() and (got <= true + 1e-12).all()
    assert eng.min_clearance() == float(true.min())
