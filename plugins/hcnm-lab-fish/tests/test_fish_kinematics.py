"""The fish against Eq. 27 and the motion model built on it (hcnm_lab_fish.fish)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hcnm_lab.core.errors import ConfigError
from hcnm_lab.engine.robots import Command, RobotState
from hcnm_lab.testing import conf_block

from hcnm_lab_fish.fish import FishCfg, FishRobot, body_wave, body_wave_slope

DT = 0.1


def fish_cfg(**kw) -> FishCfg:
    """conf/robot/fish.yaml's fish, with ``kw``."""
    return conf_block(FishCfg, "robot", "robot=fish", **kw)


def fish(**kw) -> FishRobot:
    return FishRobot(fish_cfg(**kw), DT, np.random.default_rng(0))


def test_eq27_at_known_points():
    c1, c2, lam, f = 0.05, 0.2, 0.4, 1.0
    k, w = 2 * math.pi / lam, 2 * math.pi * f
    env = c1 * 0.3 + c2 * 0.3**2  # envelope at the tail tip: 0.033 m
    t_crest = (math.pi / 2 - k * 0.3) / w  # omega t + k x = pi / 2 at x = 0.3
    assert body_wave(0.3, t_crest, c1, c2, k, w) == pytest.approx(0.033, abs=1e-12)
    assert body_wave(0.3, t_crest + 0.5 / f, c1, c2, k, w) == pytest.approx(-env, abs=1e-12)
    assert body_wave(0.3, t_crest + 0.25 / f, c1, c2, k, w) == pytest.approx(0.0, abs=1e-12)
    assert body_wave(0.0, 0.37, c1, c2, k, w) == 0.0  # no envelope at the snout
    # As written, the phase omega t + k x is constant along x = x0 - lam f t: the wave's
    # shape moves headwards at lambda * f (module docstring: the model is indifferent).
    dx = 0.05
    assert body_wave(0.15, 0.1 + dx / (lam * f), c1, c2, k, w) / (c1 * 0.15 + c2 * 0.0225) == \
        pytest.approx(body_wave(0.2, 0.1, c1, c2, k, w) / (c1 * 0.2 + c2 * 0.04), abs=1e-12)


def test_slope_is_the_x_derivative_of_eq27():
    c1, c2, k, w = 0.05, 0.2, 2 * math.pi / 0.4, 2 * math.pi
    for x, t in [(0.0, 0.1), (0.12, 0.33), (0.3, 0.9)]:
        h = 1e-6
        fd = (body_wave(x + h, t, c1, c2, k, w) - body_wave(x - h, t, c1, c2, k, w)) / (2 * h)
        assert body_wave_slope(x, t, c1, c2, k, w) == pytest.approx(fd, rel=1e-6, abs=1e-9)


def test_midline_is_eq27_minus_its_least_squares_line():
    fb = fish()
    xs = np.linspace(0.0, 0.3, 3001)
    for t in (0.0, 0.13, 0.5, 0.77):
        wave = np.array([body_wave(x, t, fb.c1, fb.c2, fb.k, fb.omega) for x in xs])
        slope, icpt = np.polyfit(xs, wave, 1)  # independent recoil line
        for x in (0.0, 0.05, 0.15, 0.3):
            want = body_wave(x, t, fb.c1, fb.c2, fb.k, fb.omega) - (slope * x + icpt)
            assert fb.midline(x, t) == pytest.approx(want, abs=2e-5)


def test_head_sways_and_yaws_with_the_wave():
    fb = fish()
    ts = np.arange(0, 1.0, 0.001)
    sway = max(abs(fb.midline(0.0, t)) for t in ts)
    yaw = max(abs(fb.head_yaw(t)) for t in ts)
    assert 0.005 < sway < 0.03  # millimetres to centimetres for a 0.3 m fish
    assert math.radians(3) < yaw < math.radians(20)
    # delta = -atan(dy/dx) at the head circle, y the recoiled midline.
    t, h = 0.31, 1e-6
    dydx = (fb.midline(fb.x_head + h, t) - fb.midline(fb.x_head - h, t)) / (2 * h)
    assert fb.head_yaw(t) == pytest.approx(-math.atan(dydx), abs=1e-7)
    still = fish(c1=0.0, c2=0.0)
    assert all(still.head_yaw(t) == 0.0 for t in ts[::50])


def test_forward_speed_follows_the_tail_and_averages_to_speed():
    fb = fish()
    ticks = [fb.forward_speed(i * DT) for i in range(10)]  # one beat at f = 1 Hz
    assert np.mean(ticks) == pytest.approx(fb.speed, abs=1e-12)
    assert max(ticks) <= 2 * fb.speed + 1e-12
    t0 = (math.pi / 2 - fb.k * fb.length) / fb.omega  # tail at its extreme: no thrust
    assert fb.forward_speed(t0) == pytest.approx(0.0, abs=1e-12)


def test_advance_swims_along_the_swayed_heading():
    fb = fish()
    s = RobotState(1.0, 1.0, 0.0)
    fb.begin(s, Command(0.0, 0.2, 0))
    moved, tick, off_line = 0.0, 0, 0.0
    while True:
        tick += 1
        x0, y0 = s.x, s.y
        done = fb.step(s, tick)
        d = math.hypot(s.x - x0, s.y - y0)
        delta = fb.head_yaw(tick * DT)
        assert s.heading == pytest.approx(delta, abs=1e-12)  # psi stays 0, the head yaws
        assert d == pytest.approx(min(fb.forward_speed(tick * DT) * DT, 0.2 - moved), abs=1e-12)
        if d > 0:
            assert math.atan2(s.y - y0, s.x - x0) == pytest.approx(delta, abs=1e-9)
        moved += s.moved
        off_line = max(off_line, abs(s.y - 1.0))
        if done:
            break
    assert moved == pytest.approx(0.2, abs=1e-9)
    assert 0.2 / (2 * fb.speed) / DT <= tick <= 0.2 / fb.speed / DT + 10
    assert off_line > 1e-4  # the yaw weaves it about the straight line ...
    assert s.y == pytest.approx(1.0, abs=1e-9)  # ... and cancels over whole beats (2 here)


def test_turn_in_place_about_the_centre_keeps_the_sway_out_of_psi():
    fb = fish()
    s = RobotState(0.0, 0.0, 0.0)
    fb.begin(s, Command(math.radians(45), 0.0, 0))
    tick = 0
    while not fb.step(s, (tick := tick + 1)):
        pass
    assert (s.x, s.y) == (0.0, 0.0)
    assert tick == math.ceil(45 / (fb.cfg.turn_rate_deg_s * DT))
    assert fb.mean_heading(s) == pytest.approx(math.radians(45), abs=1e-12)
    assert s.heading == pytest.approx(math.radians(45) + fb.head_yaw(tick * DT), abs=1e-12)


def test_body_is_a_chain_of_circles_from_snout_to_tail():
    fb = fish()
    assert fb.body_radius == 0.05
    s = RobotState(1.0, 2.0, math.pi / 2)
    fb.begin(s, Command(0.0, 0.0, 1))
    pts = np.array(fb.bodies(s, 0))
    assert len(pts) == 5  # 0.3 m at most one radius apart
    assert pts[:, 0] == pytest.approx(np.full(5, 1.0), abs=1e-12)  # along the heading (+y)
    # Front of the head circle at the snout, back of the tail circle at the tail tip.
    assert pts[0, 1] + fb.radius == pytest.approx(2.0 + fb.length / 2, abs=1e-12)
    assert pts[-1, 1] - fb.radius == pytest.approx(2.0 - fb.length / 2, abs=1e-12)
    assert np.all(np.diff(pts[:, 1]) < 0)
    assert fb.bodies(s, 7) == fb.bodies(s, 0)  # the swept shape does not wag in place


def test_a_big_wave_widens_the_body_where_it_swings():
    fb = fish(c1=0.2, c2=0.5)
    wide = [(a, lat) for a, lat in fb.offsets if lat]
    assert wide, "a tail swinging more than half a radius must widen the body"
    for ahead, lat in wide:
        x = fb.x_centre - ahead
        ts = np.arange(0, 1.0, 0.0005)
        swing = max(abs(fb.midline(x, t) - fb.midline(fb.x_centre, t)) for t in ts)
        assert abs(lat) == pytest.approx(swing, rel=1e-3)


@pytest.mark.parametrize("kw, key", [({"f": 3.0}, "robot.f"),
                                     ({"body_length": 0.05}, "robot.body_length"),
                                     ({"wavelength": 0.0}, "robot.wavelength"),
                                     ({"c1": float("nan")}, "robot.c1")])
def test_bad_parameters_are_one_line_config_errors(kw, key):
    with pytest.raises(ConfigError) as err:  # the block checks itself, then with the clock
        fish_cfg(**kw).check_clock(DT)
    assert err.value.key == key
    assert "\n" not in str(err.value)


def test_the_tail_beat_is_checked_against_the_clock_before_any_build(compose_cfg):
    from hcnm_lab.config.settings import settings_from

    with pytest.raises(ConfigError) as err:
        settings_from(compose_cfg("robot=fish", "robot.f=3.0"))
    assert err.value.key == "robot.f" and "sim.dt" in err.value.message
