"""Discrete states (hcnm_lab/sensing/states.py): the static sectors' levels on hand-made
readings, the mixed-radix codes and sizes they give, and the default left as it was."""

import itertools
import math

import numpy as np
import pytest

from hcnm_lab.config.assemble import assemble
from hcnm_lab.core.errors import ConfigError
from hcnm_lab.core.schema import SubtasksCfg
from hcnm_lab.sensing.kernels import discretize
from hcnm_lab.sensing.sensor import Readings
from hcnm_lab.sensing.states import FEATURES, STATE_FEATURES, STATIC, StateSpace, encode
from hcnm_lab.testing import conf_block

FAR = (2.0, 2.0, 2.0)


def readings(static=FAR, d_target=5.0, theta=0.0):
    return Readings(static, FAR, d_target, theta, None)


def subtasks(**kw):
    """conf/subtasks/signed.yaml untuned, with the paper's N thresholds (``d_m``), and
    ``kw``."""
    return conf_block(SubtasksCfg, "subtasks", "subtasks=signed", "~subtasks/tuned@subtasks",
                      **{"d_near_static": None, "d_near_dynamic": None, **kw})


def graded(**kw):
    return StateSpace(subtasks(d_near_static=0.5, static_levels=3, **kw))


def test_default_is_two_levels_and_binary_codes():
    cfg = subtasks()
    assert cfg.static_levels == 2 and cfg.d_very_near_static is None
    sp = StateSpace(subtasks(d_near_static=0.5))
    # Binary sectors: 2^3 * 2 * 3 (S1), 2^6 * 2 (S2), 2 * 3 (S3), 2^8 * 3 (all).
    assert [sp.size(n) for n in ("static", "dynamic", "target", "all")] == [48, 128, 6, 768]
    f = sp.features(readings((0.1, 0.4, 0.6)))
    assert (f["s_l"], f["s_f"], f["s_r"]) == (1, 1, 0)  # very near still reads N, 1
    # The code is the plain binary one: s_l s_f s_r tar, then theta in base 3.
    assert sp.state(f, "static") == ((1 * 2 + 1) * 2 + 0) * 2 * 3 + 0
    assert sp.describe("static", sp.state(f, "static")) == "s_l=N s_f=N s_r=F tar=F theta=zero"


def test_three_levels_grade_each_static_sector():
    sp = graded(d_very_near_static=0.2)
    f = sp.features(readings((0.15, 0.2, 0.35)))
    assert (f["s_l"], f["s_f"], f["s_r"]) == (2, 2, 1)  # <= 0.2 VN, <= 0.5 N
    f = sp.features(readings((0.5, 0.51, 2.0)))
    assert (f["s_l"], f["s_f"], f["s_r"]) == (1, 0, 0)
    # Movers, target and theta are read as before.
    f = sp.features(readings((0.1, 0.1, 0.1), d_target=0.5, theta=math.radians(-40)))
    assert (f["d_l"], f["d_f"], f["d_r"], f["tar"], f["theta"]) == (0, 0, 0, 1, 2)


def test_very_near_threshold_defaults_to_half_the_static_one():
    assert graded().d_very_near_static == pytest.approx(0.25)
    sp = StateSpace(subtasks(d_m=0.3, static_levels=3))  # no d_near_static: d_m
    assert sp.d_very_near_static == pytest.approx(0.15)
    assert sp.features(readings((0.15, 0.16, 0.31)))["s_l"] == 2


def test_three_levels_sizes_codes_and_descriptions():
    sp = graded()
    assert [sp.size(n) for n in ("static", "dynamic", "target", "all")] == [
        27 * 2 * 3, 27 * 8 * 2, 2 * 3, 27 * 8 * 2 * 2 * 3]
    # Every reachable static feature vector has its own code inside the space, and
    # describe() reads it back.
    seen = set()
    for s_l, s_f, s_r, tar, th in itertools.product(range(3), range(3), range(3), range(2),
                                                    range(3)):
        f = {"s_l": s_l, "s_f": s_f, "s_r": s_r, "tar": tar, "theta": th}
        code = sp.state(f, "static")
        assert 0 <= code < sp.size("static")
        seen.add(code)
        words = dict(kv.split("=") for kv in sp.describe("static", code).split())
        assert [words[k] for k in ("s_l", "s_f", "s_r")] == [
            ("F", "N", "VN")[v] for v in (s_l, s_f, s_r)]
    assert len(seen) == sp.size("static")
    assert sp.state({"s_l": 2, "s_f": 0, "s_r": 1, "tar": 0, "theta": 1}, "static") == (
        encode({"s_l": 2, "s_f": 0, "s_r": 1, "tar": 0, "theta": 1},
               STATE_FEATURES["static"], {"s_l": 3, "s_f": 3, "s_r": 3, "theta": 3}))


def test_a_very_near_sector_still_selects_static_avoidance():
    p = graded().perceive(readings((2.0, 0.1, 2.0)))
    assert p.subtask == STATIC and p.features["s_f"] == 2
    assert "s_f=VN" in graded().describe("static", p.states["static"])


@pytest.mark.parametrize(("kw", "key"), [
    ({"static_levels": 4}, "subtasks.static_levels"),
    ({"static_levels": 1}, "subtasks.static_levels"),
    ({"d_very_near_static": -0.1}, "subtasks.d_very_near_static"),
    ({"d_near_static": 0.5, "d_very_near_static": 0.5}, "subtasks.d_very_near_static"),
    ({"d_very_near_static": 0.95}, "subtasks.d_very_near_static"),  # d_m 0.9
])
def test_levels_and_threshold_are_checked(kw, key):
    with pytest.raises(ConfigError) as err:
        subtasks(**kw)
    assert err.value.key == key


def test_very_near_threshold_must_clear_the_robot_d_s():
    with pytest.raises(ConfigError) as err:
        assemble(["env=static", "subtasks.static_levels=3", "subtasks.d_very_near_static=0.08"])
    assert err.value.key == "subtasks.d_very_near_static"
    assert "robot.d_s" in str(err.value)


def test_default_config_reads_as_before():
    s, w = assemble(["env=static", "learner=hcnm"])
    assert s.subtasks.static_levels == 2
    assert w.space.size("static") == 48
    assert w.learner.h.branches[STATIC].n_states == 48


@pytest.mark.parametrize("learner", ["hcnm", "cnm", "hrlm"])
def test_every_learner_sizes_its_tables_to_the_graded_state(learner):
    from hcnm_lab.runner import play_round

    s, w = assemble(["env=static", f"learner={learner}", "subtasks.static_levels=3",
                     "sim.round_time_limit_s=20"])
    h = w.learner.h
    want = {"static": 162, "dynamic": 432, "target": 6, "all": 2592}
    assert all(b.n_states == want[b.space] for b in h.branches)
    rec = play_round(w).records  # states past the binary range index the tables
    assert rec["round/decisions"] > 0


@pytest.mark.parametrize("kw", [{}, {"theta": "binary"}, {"static_levels": 3},
                                {"static_levels": 3, "theta": "binary", "theta_ds_deg": 45.0}],
                         ids=["default", "binary-theta", "three-levels", "both"])
def test_the_kernels_grading_is_the_spaces(kw):
    """The compiled grading at a behaviour's end (kernels.discretize, what
    perceive_coded keys on) gives the features StateSpace.features gives, on random
    readings and on readings one float either side of every threshold."""
    sp = StateSpace(subtasks(d_near_static=0.5, **kw))
    levels = sp.levels()
    rng = np.random.default_rng(3)
    edges = {"s": [sp.d_near_static, sp.d_very_near_static], "d": [sp.d_near_dynamic],
             "th": [sp.theta_zero, -sp.theta_zero, 0.0], "td": [sp.theta_ds, -sp.theta_ds]}

    def near(key, scale):
        if rng.random() < 0.5:
            return float(rng.uniform(-scale, scale) if key in ("th", "td")
                         else rng.uniform(0.0, scale))
        v = float(rng.choice(edges[key]))
        return float(np.nextafter(v, rng.choice([-np.inf, np.inf]))) if rng.random() < 0.6 else v

    sizes = [sp.sizes.get(n, 2) for n in FEATURES if n != "tar"]
    seen = set()
    for _ in range(4000):
        out = np.zeros(10)
        out[:3] = [near("s", 1.0) for _ in range(3)]
        out[3:6] = [near("d", 1.5) for _ in range(3)]
        out[6] = near("th", math.pi)
        out[7] = math.nan if rng.random() < 0.3 else near("td", math.pi)
        code = discretize(out, levels)
        digits = []
        for k in reversed(sizes):
            digits.append(code % k)
            code //= k
        v = out.tolist()  # Python floats, as the sensor gives them
        r = Readings(tuple(v[:3]), tuple(v[3:6]), 5.0, v[6], None if math.isnan(v[7]) else v[7])
        want = sp.features(r)
        assert code == 0 and digits[::-1] == [want[n] for n in FEATURES if n != "tar"]
        seen.add(tuple(digits))
    assert len(seen) > 100  # many feature combinations were graded
    # danger: course needs the closest approach, computed in Python: not graded there
    course = StateSpace(subtasks(danger="course"))
    assert len(course.levels()) == 0 and discretize(np.zeros(10), course.levels()) == -1


def test_a_perception_is_read_only_and_pickles_and_copies():
    """Perceptions of the same features share their feature and state mappings, so the
    mappings are read-only; a perception still pickles and deep-copies to an equal one."""
    import copy
    import pickle

    sp = StateSpace(subtasks(d_near_static=0.5))
    a, b = sp.perceive(readings((0.1, 2.0, 2.0))), sp.perceive(readings((0.2, 2.0, 2.0)))
    assert a.features is b.features and a.states is b.states
    with pytest.raises(TypeError):
        a.features["s_l"] = 0
    for twin in (pickle.loads(pickle.dumps(a)), copy.deepcopy(a)):
        assert twin == a and twin.features == a.features
        with pytest.raises(TypeError):
            twin.states["static"] = 0
