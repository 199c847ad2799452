"""The event engine plays the same run as the per-tick reference, bit for bit.

``sim.engine=events`` plays a behaviour in one call (the compiled kernel for the disk, a
Python loop for robots with their own motion) and schedules one simpy event;
``sim.engine=ticks`` yields a timeout every tick. Every scene (the paper's, the held-out
set, the benchmark and the fish's pond) and both robots must give identical records,
trajectories and learner decisions.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import shapely
from scene_helpers import scene
from shapely import affinity

from hcnm_lab.config.build import build_world
from hcnm_lab.config.composition import compose
from hcnm_lab.config.settings import settings_from
from hcnm_lab.core.schema import RobotCfg
from hcnm_lab.engine import kernels
from hcnm_lab.engine.robots import Command, DiskRobot
from hcnm_lab.engine.sim import Engine
from hcnm_lab.engine.world import DynamicObstacle
from hcnm_lab.runner import play_round
from hcnm_lab.testing import conf_block

SCENES = sorted(p.stem for p in (Path(__file__).parents[1] / "conf" / "env").glob("*.yaml"))
#: Polygon movers (a turning box, a non-rotating L on a timetable) beside a disk.
POLYGON_MOVERS = Path(__file__).parent / "scenes" / "polygon_movers.yaml"
CASES = [[f"env={name}", "learner=hcnm"] for name in SCENES] + [
    ["env=mixed", "learner=hrlm", "sim.recovery=restore"],
    ["env=dynamic", "learner=cnm"],
    ["env=fishpond", "robot=fish", "subtasks=pond", "learner=hcnm"],
    ["env=static", "robot=fish", "learner=hcnm"],
    [f"env={POLYGON_MOVERS}", "learner=hcnm"],
    [f"env={POLYGON_MOVERS}", "learner=hrlm", "sim.recovery=restore"],
    [f"env={POLYGON_MOVERS}", "robot=fish", "learner=hcnm"],
    # the recoveries that leave the robot at its last free pose or end the round there
    ["env=mixed", "learner=hcnm", "sim.recovery=stop"],
    [f"env={POLYGON_MOVERS}", "learner=hrlm", "sim.recovery=stop"],
    ["env=mixed", "learner=hcnm", "sim.recovery=end"],
    ["env=mixed", "learner=cnm", "subtasks.sectors=min"],  # Eq. 21 by the least sector
    ["env=fishpond", "robot=fish", "subtasks=pond", "learner=hcnm", "sim.recovery=end"],
]


def _rounds(overrides: list[str], engine: str, rounds: int = 2) -> list:
    s = settings_from(compose(["tracking=none", "seed=11", f"sim.engine={engine}",
                               *overrides]))
    w = build_world(s)
    assert w.engine.engine == engine
    out = []
    for i in range(rounds + 1):
        res = play_round(w, greedy=i == rounds)
        rec = {k: v for k, v in res.records.items() if k != "round/wall_time_s"}
        out.append((rec, res.trajectory, res.decisions))
    return out


@pytest.mark.parametrize("overrides", CASES,
                         ids=lambda o: "-".join(Path(v.split("=")[1]).stem for v in o))
def test_engines_agree(overrides):
    n = 6 if "sim.recovery=end" in overrides else 2  # rounds cut short at a contact
    ticks, events = _rounds(overrides, "ticks", n), _rounds(overrides, "events", n)
    for i, ((rt, tt, dt), (re, te, de)) in enumerate(zip(ticks, events, strict=True), 1):
        assert rt.keys() == re.keys()
        for k in rt:  # NaN (no path ratio) compares equal to NaN
            assert rt[k] == re[k] or (math.isnan(rt[k]) and math.isnan(re[k])), \
                f"round {i}: {k} {rt[k]} != {re[k]}"
        assert tt.shape == te.shape and tt.tobytes() == te.tobytes(), f"round {i}: trajectory"
        assert dt == de, f"round {i}: decisions"
    assert sum(r["round/decisions"] for r, _, _ in events) > 20  # the runs did something


@pytest.mark.parametrize("name", ["mixed", "utrap", "heldout_clutter", "heldout_timed_door",
                                  "scaled"])
def test_free_region_grid_is_shapely(name):
    """The kernel's static test gives shapely's answer wherever it answers, and answers
    almost everywhere; right on an edge it defers."""
    s = settings_from(compose(["tracking=none", f"env={name}"]))
    field = build_world(s, path_ratio=False).engine.field
    grid = kernels.Grid(field.free)
    args = grid.packed()
    rng = np.random.default_rng(0)
    w, h = s.env.arena
    pts = rng.uniform([-0.5, -0.5], [w + 0.5, h + 0.5], size=(20000, 2))
    # points within a few micrometres of the boundary, on both sides
    e = grid.edges[rng.integers(len(grid.edges), size=5000)]
    u = rng.uniform(0, 1, size=(5000, 1))
    near = e[:, :2] + u * (e[:, 2:] - e[:, :2]) + rng.normal(0, 1e-6, size=(5000, 2))
    pts = np.vstack([pts, near])
    want = shapely.contains_xy(field.free, pts[:, 0], pts[:, 1])
    got = np.array([kernels.free_at(x, y, *args) for x, y in pts])
    answered = got >= 0
    assert np.array_equal(got[answered] == 1, want[answered])
    assert answered[:20000].all()
    assert answered[20000:].mean() > 0.99
    # exactly on a vertex: not inside (shapely's contains excludes the boundary)
    vx, vy = grid.edges[0, :2]
    assert kernels.free_at(vx, vy, *args) in (-1, 0) and not shapely.contains_xy(field.free, vx, vy)


def test_ticks_on_an_edge_line_are_played_by_shapely():
    """A robot driving along the line of a free-region edge puts every tick within NEAR
    of it: the kernel hands those ticks to the Python path, and the run is unchanged."""
    base = scene(obstacles=[{"shape": "box", "center": [5, 5], "size": [2, 2]}])
    outs, trajs, deferred = {}, {}, {}
    for mode in ("ticks", "events"):
        eng = Engine(base, DiskRobot(conf_block(RobotCfg, "robot"), 0.1), 0.1, 60.0, engine=mode)
        grid = kernels.Grid(eng.field.free)
        horiz = grid.edges[(grid.edges[:, 1] == grid.edges[:, 3])
                           & (np.abs(grid.edges[:, 2] - grid.edges[:, 0]) < 3.0)]
        x1, y_line, x2, _ = horiz[np.argmax(horiz[:, 1])]  # the top edge of the grown box
        eng.scene.start = (min(x1, x2) - 1.0, y_line, 0.0)
        got = []

        def agent(eng=eng, got=got):
            for _ in range(6):
                out = yield eng.execute(Command(0.0, 0.5))
                got.append((out.ticks, out.collided, out.obstacle))

        env = eng.reset()
        env.run(until=env.process(agent()))
        outs[mode], trajs[mode] = got, eng.trajectory()
        deferred[mode] = eng.deferred
    assert outs["ticks"] == outs["events"]
    assert trajs["ticks"].tobytes() == trajs["events"].tobytes()
    assert deferred["events"] > 0 and deferred["ticks"] == 0
    assert any(c for _, c, _ in outs["events"])  # it drove onto the boundary and collided


#: Mover bodies for the geometry tests: a turned box, a non-convex L, a thin sliver.
BODIES = [np.asarray(affinity.rotate(shapely.box(-0.45, -0.2, 0.45, 0.2), 25).exterior.coords)[:-1],
          np.array([[-0.4, -0.3], [0.4, -0.3], [0.4, -0.05], [-0.15, -0.05], [-0.15, 0.4],
                    [-0.4, 0.4]]),
          np.array([[0.0, 0.0], [1.0, 0.02], [0.0, 0.04]])]


@pytest.mark.parametrize("body", BODIES, ids=["box", "L", "sliver"])
def test_the_kernels_point_polygon_distance_is_shapelys(body):
    poly = shapely.Polygon(body)
    rng = np.random.default_rng(3)
    pts = rng.uniform(-1.2, 1.2, size=(4000, 2))
    # and points within a few micrometres of the edges, both sides
    i = rng.integers(len(body), size=1000)
    u = rng.uniform(0, 1, size=(1000, 1))
    near = body[i] + u * (np.roll(body, -1, axis=0)[i] - body[i])
    pts = np.vstack([pts, near + rng.normal(0, 1e-6, size=near.shape)])
    want = shapely.distance(poly, shapely.points(pts))
    got = np.sqrt([kernels.polygon_dist2(x, y, body, 0, len(body)) for x, y in pts])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    inside = shapely.contains_xy(poly, pts[:, 0], pts[:, 1])
    assert (got[inside] == 0).all() and (got[:4000][~inside[:4000]] > 0).all()


@pytest.mark.parametrize("rotate", [True, False])
def test_a_body_turned_by_its_heading_is_shapelys(rotate):
    """kernels.body_dist2 (the mover at a pose) against the body's shapely polygon there
    (world.DynamicObstacle.body_at), and kernels.touching against that distance."""
    body = BODIES[1]
    m = DynamicObstacle(np.array([[0.0, 0.0]]), 0.0, 0.2, body=body, rotate=rotate)
    rng = np.random.default_rng(4)
    verts = np.ascontiguousarray(body)
    bodies = np.array([[0.0, 0, len(body), float(rotate)]])
    inflate = 0.35
    bodies[0, 0] = (m.extent + inflate) ** 2
    for mx, my, h in rng.uniform([2, 2, -math.pi], [4, 4, math.pi], size=(20, 3)):
        poly = m.body_at(mx, my, h)
        pts = rng.uniform([mx - 1.5, my - 1.5], [mx + 1.5, my + 1.5], size=(200, 2))
        want = shapely.distance(poly, shapely.points(pts))
        got = np.sqrt([kernels.body_dist2(x, y, mx, my, h, rotate, verts, 0, len(body))
                       for x, y in pts])
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
        dyn = np.array([[[mx, my, h]]])
        touch = [kernels.touching(dyn, 0, x, y, bodies, verts, inflate ** 2) for x, y in pts]
        keep = np.abs(want - inflate) > 1e-9
        assert np.array_equal(np.array(touch)[keep], (want < inflate)[keep])


@pytest.mark.parametrize("overrides", [
    ["env=mixed", "learner=hcnm"],
    ["env=mixed", "learner=hrlm", "subtasks.static_levels=3", "subtasks.theta=binary"],
    ["env=dynamic", "learner=cnm", "subtasks.danger=course"],
    [f"env={POLYGON_MOVERS}", "learner=hcnm", "subtasks.mover_side_deg=180"],
    ["env=heldout_timed_door", "learner=hcnm", "sim.round_time_limit_s=40"],
], ids=["mixed", "graded", "course", "polygons", "time-limit"])
def test_the_reading_made_where_a_behaviour_ends_is_the_one_perceive_makes(overrides):
    """The event engine's kernel reads the sensor and grades the features where each
    behaviour ends (one compiled call a decision): every such perception equals the
    one the sensor and the state space make at that moment by themselves, movers past
    the round's limit included."""
    s = settings_from(compose(["tracking=none", "seed=5", *overrides]))
    w = build_world(s)
    eng, sensor, space = w.engine, w.sensor, w.space
    fused = []
    perceive = w.perceive

    def checked():
        p = perceive()
        if eng.was_read():
            st = eng.state
            own = space.perceive(sensor.read_row(st.x, st.y, st.heading, eng.row(), eng.tracks,
                                                 eng.dyn_moving, eng.dyn_speed))
            assert p == own, f"decision {eng.decision} at tick {eng.tick}"
            fused.append(eng.tick >= eng.limit_ticks)
        return p

    w.perceive = checked
    for i in range(3):
        play_round(w, greedy=i == 2)
    assert len(fused) > 100
    if "sim.round_time_limit_s=40" in overrides:
        assert any(fused)  # a reading at the limit, with the movers' last row


@pytest.mark.slow
def test_a_robot_moved_after_its_behaviour_is_read_again():
    """The kernel's reading is of the pose where the behaviour ended: once anything
    moves the robot, or a new round starts, perceive reads the sensor itself."""
    w = build_world(settings_from(compose(["tracking=none", "env=mixed"])))
    eng = w.engine
    env = eng.reset()
    ev = eng.execute(Command(advance=0.2))
    env.run(until=ev)
    assert eng.was_read()
    before = w.perceive()
    eng.state.x += 0.3
    assert not eng.was_read()
    after = w.perceive()
    assert after.readings.d_target != before.readings.d_target
    eng.reset()
    assert not eng.was_read()
    # the reference engine and a scene whose edges an STRtree narrows never read in the kernel
    for over in (["sim.engine=ticks"], ["env=scaled"]):
        w = build_world(settings_from(compose(["tracking=none", *over])))
        env = w.engine.reset()
        env.run(until=w.engine.execute(Command(advance=0.2)))
        assert not w.engine.was_read()
