"""The potential field: its force, its choice of behaviour, and whole rounds."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import shapely
from hcnm_lab.config.assemble import assemble
from hcnm_lab.runner import play_round
from hcnm_lab.sensing.sensor import Readings

FAR = (2.0, 2.0, 2.0)
HERE = Path(__file__).resolve().parent


def world(compose_cfg, *overrides, env_file="one_obstacle.yaml"):
    """A world with the potential field, in a scene beside these tests."""
    cfg = compose_cfg("learner=potential_field", *overrides, env_file=HERE / env_file)
    return assemble(cfg=cfg)[1]


def test_registered_from_the_plugin():
    from hcnm_lab.config.plugins import load_plugins
    from hcnm_lab.core.registry import LEARNERS

    load_plugins()
    assert LEARNERS.get("potential_field").source == "hcnm-lab-potential-field"


def test_force_points_at_the_target_and_away_from_obstacles(compose_cfg):
    pf = world(compose_cfg).learner
    assert pf.desired_turn(Readings(FAR, FAR, 5.0, 0.0, None)) == pytest.approx(0.0)
    assert pf.desired_turn(Readings(FAR, FAR, 5.0, 0.7, None)) == pytest.approx(0.7)
    # An obstacle close on the left pushes the wanted direction to the right.
    assert pf.desired_turn(Readings((0.3, 2.0, 2.0), FAR, 5.0, 0.0, None)) < -0.3
    # Dead ahead, with the target behind it: the vortex leads round the freer side.
    ahead = Readings((1.0, 0.3, 0.5), FAR, 5.0, 0.0, None)
    assert pf.desired_turn(ahead) > math.radians(45)  # left is freer
    fx, fy = pf.force(Readings((0.5, 0.3, 1.0), FAR, 5.0, 0.0, None))
    assert fy < 0  # right is freer


def test_plan_picks_the_leaf_turning_closest_to_the_force(compose_cfg):
    w = world(compose_cfg)
    pf = w.learner
    obs = w.space.perceive(Readings(FAR, FAR, 5.0, math.radians(-12), None))  # target sub-task
    dec = pf.act(obs)
    assert dec.path == "a1/a311"  # -10 deg is the closest turn to -12 deg in A31
    obs = w.space.perceive(Readings(FAR, FAR, 5.0, 0.0, None))
    assert pf.act(obs).path == "a3"  # straight: the 200 mm advance beats the 100 mm a313


def test_reaches_the_goal_round_an_obstacle_without_collision(compose_cfg):
    w = world(compose_cfg)
    sc = w.engine.scene
    line = shapely.LineString([sc.start[:2], sc.goal])
    assert line.intersects(sc.obstacle_union)  # the obstacle does block the straight way
    first, second = play_round(w), play_round(w)
    rec = first.records
    assert rec["round/success"] == 1.0
    assert rec["round/collisions"] == 0.0
    assert rec["round/min_clearance_m"] >= w.engine.robot.d_s
    assert 1.0 < rec["round/path_ratio"] < 1.3
    # It does not learn: the second round is the first again.
    np.testing.assert_array_equal(first.trajectory, second.trajectory)


def test_the_vortex_leaves_the_local_minimum_of_an_obstacle_dead_ahead(compose_cfg):
    # Target straight ahead behind an obstacle, both sides alike: attraction and the
    # front repulsion are collinear, so the plain field only says "on" or "back".
    ahead = Readings((0.6, 0.3, 0.6), FAR, 5.0, 0.0, None)
    plain = world(compose_cfg, "learner.vortex=false").learner
    assert abs(plain.desired_turn(ahead)) in (pytest.approx(0.0), pytest.approx(math.pi))
    vortex = world(compose_cfg).learner
    assert vortex.desired_turn(ahead) > math.radians(30)  # a tie goes round to the left


def test_bad_gain_is_a_one_line_config_error(compose_cfg):
    from hcnm_lab.core.errors import ConfigError

    with pytest.raises(ConfigError, match=r"^learner.k_rep: must be a number >= 0"):
        world(compose_cfg, "learner.k_rep=-1")
