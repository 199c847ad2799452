"""Learners: Eq. 4 and Eq. 12 on a real hierarchy, the SMDP Q update, save/load,
short runs of every learner on every scene, and whole-run determinism."""

import json
import math

import numpy as np
import pytest

from hcnm_lab.config.assemble import assemble
from hcnm_lab.config.plugins import load_plugins
from hcnm_lab.config.settings import settings_from
from hcnm_lab.core.errors import UserError
from hcnm_lab.core.registry import LEARNERS
from hcnm_lab.engine.sim import Outcome
from hcnm_lab.learning.base import Decision
from hcnm_lab.learning.hcnm import HCNMParams
from hcnm_lab.runner import play_round, run_rounds
from hcnm_lab.sensing.sensor import Readings
from hcnm_lab.sensing.states import DYNAMIC, STATIC, TARGET

SCENES = ["static", "dynamic", "mixed", "utrap"]
load_plugins()
#: Every registered learner: the built-in three and those of installed plugins.
ALL_LEARNERS = LEARNERS.names()
SHORT = ["sim.round_time_limit_s=20", "max_rounds=2"]
FAR3 = (2.0, 2.0, 2.0)


def world(cfg_for, *ov):
    return assemble(cfg=cfg_for(*ov))[1]


def perception(w, readings):
    return w.space.perceive(readings)


def far_readings(theta=0.0):
    return Readings((2.0, 2.0, 2.0), (2.0, 2.0, 2.0), 5.0, theta, None)


def test_builtin_learners_are_registered(cfg_for):
    cfg_for()  # loads built-ins and plugins
    assert {"hcnm", "cnm", "hrlm"} <= set(LEARNERS.names())


def test_table1_hierarchy_shape(cfg_for):
    w = world(cfg_for, "learner=hcnm")
    h = w.learner.h
    assert [b.name for b in h.branches] == ["static", "dynamic", "target"]
    # Level 1 per sub-task, refinements: static a1, a2; dynamic a1, a2, a3; target a1, a2.
    assert len(h.nodes) == 3 + 2 + 3 + 2
    assert len(h.paths(STATIC)) == 3 + 3 + 1
    assert [p for p, _ in h.paths(TARGET)][:3] == ["a1/a311", "a1/a312", "a1/a313"]
    single = world(cfg_for, "learner=cnm").learner.h
    assert len(single.nodes) == 1
    # Distinct leaves: 6 static + 9 dynamic + 6 target (a313/a323 equal advance 100 mm)
    # + a3 200 mm, minus duplicates by what they do.
    sigs = {leaf.signature() for leaf in single.nodes[0].leaves}
    assert len(sigs) == len(single.nodes[0].leaves)


def test_eq4_path_probability_is_the_product_along_the_path(cfg_for):
    w = world(cfg_for, "learner=hcnm")
    L = w.learner
    root = L.h.branches[TARGET].root
    L.P[root][4] = np.array([0.5, 0.3, 0.2])
    child = L.h.nodes[root].child_nodes[0]
    L.P[child][4] = np.array([0.6, 0.3, 0.1])
    q = L.path_probabilities(TARGET, 4)
    assert q["a1/a311"] == pytest.approx(0.5 * 0.6)
    assert q["a1/a313"] == pytest.approx(0.5 * 0.1)
    assert q["a3"] == pytest.approx(0.2)
    assert sum(q.values()) == pytest.approx(1.0)


def test_eq12_parent_value_is_max_of_child_values(cfg_for):
    w = world(cfg_for, "learner=hcnm")
    L = w.learner
    obs = perception(w, far_readings(math.radians(30)))
    assert obs.subtask == TARGET
    dec = L.act(obs)
    # Pretend the walk went a1 -> a312 and earned delta = 0.2.
    root = L.h.branches[TARGET].root
    child = L.h.nodes[root].child_nodes[0]
    s = dec.state
    L.V[child][s] = np.array([0.5, 1.0, -0.3])
    L.tried[child][s] = np.array([1.0, 0.0, 1.0])
    d = Decision(TARGET, s, [(root, s, 0), (child, s, 1)], L.h.nodes[child].leaves[1],
                 dec.e0, dec.phi0, "a1/a312")
    L.update(d, 0.2, Outcome(7), obs, 7)
    assert L.V[child][s][1] == pytest.approx(0.2)  # first time: V = delta
    assert L.V[root][s][0] == pytest.approx(0.5)  # max(0.5, 0.2, -0.3)
    L.update(d, 0.6, Outcome(7), obs, 7)
    assert L.V[child][s][1] == pytest.approx(0.2 + 0.5 * (0.6 - 0.2))  # smoothed, beta 0.5
    assert L.V[root][s][0] == pytest.approx(0.5)
    # The operant update raised the chosen child's probability at both levels.
    assert L.P[child][s][1] > 1 / 3 and L.P[root][s][0] > 1 / 3


def test_smdp_q_update_with_tau_greater_than_one(cfg_for):
    w = world(cfg_for, "learner=hrlm", "learner.alpha=0.5", "learner.discount=0.9")
    L = w.learner
    obs = perception(w, far_readings(0.0))
    root = L.h.branches[TARGET].root
    child = L.h.nodes[root].child_nodes[1]
    s = obs.states["target"]
    L.Q[root][s] = np.array([0.0, 0.4, 0.8])  # max Q(s', .) = 0.8 at the next state
    L.Q[child][s] = np.array([0.0, 0.2, 0.0])
    d = Decision(TARGET, s, [(root, s, 1), (child, s, 1)], L.h.nodes[child].leaves[1],
                 0.5, 0.4, "a2/a322")
    L.update(d, 0.05, Outcome(7), obs, 7)  # tau = 7 ticks
    target = 0.05 + 0.9**7 * 0.8
    assert L.Q[child][s][1] == pytest.approx(0.5 * 0.2 + 0.5 * target)
    assert L.Q[root][s][1] == pytest.approx(0.5 * 0.4 + 0.5 * target)
    # Arrival is terminal: no bootstrap; a collision earns collision_reward.
    L.update(d, 0.3, Outcome(7, arrived=True), obs, 7)
    assert L.Q[child][s][1] == pytest.approx(0.5 * (0.5 * 0.2 + 0.5 * target) + 0.5 * 1.0)


def test_hrlm_epsilon_decays_per_decision(cfg_for):
    w = world(cfg_for, "learner=hrlm", "learner.eps_decay=0.5")
    L = w.learner
    obs = perception(w, far_readings())
    for _ in range(3):
        L.act(obs)
    assert L.schedule_value() == pytest.approx(0.125)


@pytest.mark.parametrize("learner", ["hcnm", "cnm"])
def test_collisions_in_a_row_lift_the_temperature_floor(cfg_for, learner):
    w = world(cfg_for, f"learner={learner}", "learner.t_min=0.03",
              "learner.collision_reheat=1.2", "learner.reheat_max=1.0")
    L = w.learner
    obs = perception(w, far_readings())
    L.t_step = 10_000  # cooled far below the floor
    assert L.kt() == pytest.approx(0.03)
    hit, free = Outcome(3, collided=True, obstacle="static"), Outcome(3)
    for _ in range(3):
        L.learn(L.act(obs), hit, obs, 0.3, 3)
    assert L.kt() == pytest.approx(0.03 * 1.2**3)
    for _ in range(100):
        L.learn(L.act(obs), hit, obs, 0.3, 3)
    assert L.kt() == pytest.approx(1.0)  # capped at reheat_max
    L.learn(L.act(obs), free, obs, 0.3, 3)  # one behaviour without a collision ends it
    assert L.kt() == pytest.approx(0.03)
    for _ in range(5):
        L.learn(L.act(obs), hit, obs, 0.3, 3)
    L.begin_round()  # and so does a new round
    assert L.kt() == pytest.approx(0.03)
    L.begin_round(greedy=True)
    assert L.kt() == pytest.approx(0.03)  # eval_policy final: as learning ended
    L.eval_policy = "selection"
    assert L.kt() == 0.0  # the zero-temperature rule
    # the floor only ever rises: while the schedule is hotter it is the schedule's
    L.begin_round()
    L.t_step = 0
    L.learn(L.act(obs), hit, obs, 0.3, 3)
    assert L.kt() == pytest.approx(L.params.kb_t0 * L.params.cooling ** L.t_step)


def test_mover_threshold_sets_the_state_and_the_error(cfg_for):
    # A mover 1.2 m ahead (static sectors clear): near under a d_near_dynamic of 1.5 m
    # (the hand-set value), far under the paper's d_m (0.9 m, d_near_dynamic=null).
    r = Readings(FAR3, (2.0, 1.2, 2.0), 5.0, 0.0, 0.0)
    w = world(cfg_for, "env=mixed", "subtasks.d_near_dynamic=1.5")
    assert w.space.d_near_dynamic == 1.5
    assert perception(w, r).subtask == DYNAMIC
    e_goal = 5.0 / w.learner.orient.d_0
    assert w.learner.orient.error(DYNAMIC, r) == pytest.approx(
        e_goal + 0.3 * (1.5 - 1.2) / (1.5 - 0.1))
    paper = world(cfg_for, "env=mixed", "subtasks.d_near_dynamic=null")
    assert perception(paper, r).subtask == TARGET
    assert paper.learner.orient.error(DYNAMIC, r) == pytest.approx(e_goal)


def test_collision_reheat_1_is_the_plain_schedule(cfg_for):
    w = world(cfg_for, "learner=hcnm", "learner.collision_reheat=1.0")
    L = w.learner
    obs = perception(w, far_readings())
    L.t_step = 10_000
    for _ in range(50):
        L.learn(L.act(obs), Outcome(3, collided=True, obstacle="static"), obs, 0.3, 3)
    assert L.kt() == pytest.approx(L.params.t_min)


def test_hrlm_collisions_in_a_row_lift_the_epsilon_floor(cfg_for):
    w = world(cfg_for, "learner=hrlm", "learner.eps_min=0.01", "learner.collision_reheat=1.5",
              "learner.reheat_max=0.5")
    L = w.learner
    obs = perception(w, far_readings())
    L.decisions = 100_000  # decayed to eps_min
    assert L.epsilon() == pytest.approx(0.01)
    hit = Outcome(3, collided=True, obstacle="static")
    for _ in range(4):
        L.learn(L.act(obs), hit, obs, 0.3, 3)
    assert L.epsilon() == pytest.approx(0.01 * 1.5**4)
    for _ in range(50):
        L.learn(L.act(obs), hit, obs, 0.3, 3)
    assert L.epsilon() == pytest.approx(0.5)
    L.learn(L.act(obs), Outcome(3), obs, 0.3, 3)
    assert L.epsilon() == pytest.approx(0.01)
    L.begin_round(greedy=True)
    assert L.epsilon() == pytest.approx(L.params.eps_min)  # eval_policy final
    L.eval_policy = "selection"
    assert L.epsilon() == 0.0


@pytest.mark.parametrize(("learner", "override", "says"), [
    ("hcnm", "learner.update=foo", "learner.update: must be 'boltzmann' or 'linear'"),
    ("hcnm", "learner.t_min=0", "learner.t_min: must be a positive number; got 0.0"),
    ("hcnm", "learner.t_min=20000", "learner.t_min: must be in (0, kb_t0]"),
    ("hcnm", "learner.cooling=1.5", "learner.cooling: must be a number in (0, 1]; got 1.5"),
    ("hcnm", "learner.steps_per_temperature=0",
     "learner.steps_per_temperature: must be a number >= 1; got 0"),
    ("cnm", "learner.collision_reheat=0.5",
     "learner.collision_reheat: must be a number >= 1; got 0.5"),
    ("hcnm", "learner.p_min=0", "learner.p_min: must be a positive number; got 0.0"),
    ("hcnm", "learner.p_min=0.9999", "learner.p_min: need 0 < p_min < p_max < 1"),
    ("hrlm", "learner.alpha=0", "learner.alpha: must be a number in (0, 1]; got 0.0"),
    ("hrlm", "learner.eps_min=-0.1", "learner.eps_min: must be a number in [0, 1]; got -0.1"),
    ("hrlm", "learner.reheat_max=2", "learner.reheat_max: must be in [eps_min, 1]"),
])
def test_bad_learner_values_are_one_line_config_errors(cfg_for, learner, override, says):
    with pytest.raises(UserError) as e:
        settings_from(cfg_for(f"learner={learner}", override))
    assert str(e.value).startswith(says) and "\n" not in str(e.value)


@pytest.mark.parametrize(("learner", "override"), [("hcnm", "learner.p_min=0.4"),
                                                   ("cnm", "learner.p_min=0.1")])
def test_probability_bounds_must_fit_the_tree(cfg_for, learner, override):
    # 0.4 x 3 behaviours > 1 (HCNM's nodes); 0.1 x 19 > 1 (the single CNM's one node)
    with pytest.raises(UserError, match=r"learner.p_min: no distribution over \d+ to \d+"):
        world(cfg_for, f"learner={learner}", override)


@pytest.mark.parametrize("learner", ALL_LEARNERS)
def test_save_load_round_trip(cfg_for, tmp_path, learner):
    w = world(cfg_for, f"learner={learner}", "env=static", *SHORT)
    run_rounds(w, 2, 0)
    path = w.learner.save(tmp_path / "state.json")
    data = json.loads(path.read_text())
    assert data["learner"] == learner
    fresh = world(cfg_for, f"learner={learner}", "env=static", *SHORT)
    fresh.learner.load(path)
    for key, arrs in w.learner.arrays().items():
        for a, b in zip(arrs, fresh.learner.arrays()[key], strict=True):
            np.testing.assert_array_equal(a, b)
    if isinstance(w.learner.params, HCNMParams):  # warm start: temperature back at T_0
        assert fresh.learner.schedule_value() == w.learner.params.kb_t0


def test_a_state_the_disk_cannot_take_leaves_the_earlier_one_whole(cfg_for, tmp_path,
                                                                   request):
    """A real full disk: HRLM's state (23 KB) is saved on a tmpfs with too little room
    left for HCNM's (65 KB) even in its place. Saving HCNM's there fails in one line and
    HRLM's loads as it was, nothing else left (before, the file was cut to the part of
    HCNM's that fitted)."""
    from hcnm_lab.testing import small_disk

    d = small_disk(tmp_path / "disk", "48k", request)
    path = world(cfg_for, "learner=hrlm", "env=static").learner.save(d / "state.json")
    saved = path.read_bytes()
    w = world(cfg_for, "learner=hcnm", "env=static")
    assert len(json.dumps(w.learner.state_dict())) > 48 << 10  # more than the whole disk
    with pytest.raises(UserError) as e:
        w.learner.save(path)
    assert str(e.value) == (f"cannot save the learner state to {str(path)!r} "
                            "(No space left on device)")
    assert path.read_bytes() == saved and sorted(p.name for p in d.iterdir()) == ["state.json"]
    world(cfg_for, "learner=hrlm", "env=static").learner.load(path)


def test_load_rejects_another_learners_state(cfg_for, tmp_path):
    w = world(cfg_for, "learner=hcnm")
    path = w.learner.save(tmp_path / "s.json")
    other = world(cfg_for, "learner=hrlm")
    with pytest.raises(UserError, match="learner.init_from"):
        other.learner.load(path)
    with pytest.raises(UserError, match="missing.json: no such learner state"):
        other.learner.load(tmp_path / "missing.json")


@pytest.mark.parametrize("scene", SCENES)
@pytest.mark.parametrize("learner", ALL_LEARNERS)
def test_short_run_of_every_learner_on_every_scene(cfg_for, scene, learner):
    w = world(cfg_for, f"learner={learner}", f"env={scene}", *SHORT)
    summary = run_rounds(w, 2, 1)
    assert len(summary["rounds"]) == 2
    for r in summary["rounds"]:
        assert r["round/decisions"] > 0 and r["round/sim_time_s"] <= 20.0 + 1e-9
        assert r["round/share_static"] + r["round/share_dynamic"] + r["round/share_target"] \
            == pytest.approx(1.0)
        assert 0 < r["learner/mean_max_p"] <= 1.0
    assert "eval/success" in summary


@pytest.mark.slow
def test_whole_learning_run_is_deterministic(cfg_for):
    runs = []
    for _ in range(2):
        w = world(cfg_for, "learner=hcnm", "env=mixed", "seed=3", *SHORT)
        trajs = [play_round(w).trajectory for _ in range(2)]
        runs.append((trajs, w.learner.state_dict()))
    for a, b in zip(runs[0][0], runs[1][0], strict=True):
        np.testing.assert_array_equal(a, b)
    assert runs[0][1] == runs[1][1]
    other = world(cfg_for, "learner=hcnm", "env=mixed", "seed=4", *SHORT)
    t_other = play_round(other).trajectory
    assert t_other.shape != runs[0][0][0].shape or not np.array_equal(t_other, runs[0][0][0])


@pytest.mark.parametrize("learner", ["hcnm", "cnm", "hrlm"])
def test_a_learner_copied_or_pickled_mid_run_goes_on_as_the_original(cfg_for, learner):
    """A learner deep-copied or pickled after a round (a notebook keeping a snapshot)
    plays the next round decision for decision as the original does: its generator
    and the numbers drawn ahead of time (``Uniforms``) come with it."""
    import copy
    import pickle

    ov = (f"learner={learner}", "env=mixed", "seed=3", *SHORT)
    w = world(cfg_for, *ov)
    play_round(w)
    twins = [copy.deepcopy(w.learner), pickle.loads(pickle.dumps(w.learner))]
    want = play_round(w)
    for twin in twins:
        other = world(cfg_for, *ov)
        play_round(other)  # the engine's and robot's state after round 1, as in w
        other.learner = twin
        got = play_round(other)
        assert got.decisions == want.decisions
        np.testing.assert_array_equal(got.trajectory, want.trajectory)


def test_uniforms_are_the_generators_numbers_in_order():
    """``Uniforms.pair`` gives what single ``rng.random()`` calls give, across refills
    of its buffer (an odd size: a pair straddles two draws)."""
    from hcnm_lab.learning.operant import Uniforms

    u, rng = Uniforms(np.random.default_rng(5), n=7), np.random.default_rng(5)
    got = [x for _ in range(500) for x in u.pair()]
    assert got == [rng.random() for _ in range(1000)]


def test_danger_course_option_drives_state_and_error_alike(cfg_for):
    """``subtasks.danger: course``: theta_d reads danger when the closest approach is
    below ``course_clearance``, whatever the headings; the error's danger term follows."""
    w = world(cfg_for, "env=dynamic", "subtasks.danger=course")
    near = (2.0, 0.5, 2.0)
    crossing_but_clear = Readings(FAR3, near, 5.0, 0.0, math.pi / 2, 0.6)
    parallel_but_closing = Readings(FAR3, near, 5.0, 0.0, 0.0, 0.1)
    assert not w.space.danger(crossing_but_clear)
    assert w.space.danger(parallel_but_closing)
    o = w.learner.orient
    gap = o.error(DYNAMIC, parallel_but_closing) - o.error(DYNAMIC, crossing_but_clear)
    assert gap == pytest.approx(o.w_danger)
    paper = world(cfg_for, "env=dynamic")
    assert paper.space.danger(crossing_but_clear) and not paper.space.danger(parallel_but_closing)


@pytest.mark.parametrize(("carry", "keeps_p", "keeps_v"),
                         [("both", True, True), ("P", True, False), ("V", False, True)])
def test_warm_start_keeps_what_carry_says(cfg_for, tmp_path, carry, keeps_p, keeps_v):
    w = world(cfg_for, "learner=hcnm", "env=static", *SHORT)
    run_rounds(w, 2, 0)
    path = w.learner.save(tmp_path / "state.json")
    fresh = world(cfg_for, "learner=hcnm", "env=static", f"learner.carry={carry}", *SHORT)
    untouched = world(cfg_for, "learner=hcnm", "env=static", *SHORT).learner
    fresh.learner.load(path)
    for name, keeps in (("P", keeps_p), ("V", keeps_v), ("tried", keeps_v)):
        want = w.learner.arrays()[name] if keeps else untouched.arrays()[name]
        for got, exp in zip(fresh.learner.arrays()[name], want, strict=True):
            np.testing.assert_array_equal(got, exp)
    assert any((a != b).any() for a, b in zip(w.learner.P, untouched.P, strict=True))


def test_warm_start_can_keep_the_temperature(cfg_for, tmp_path):
    w = world(cfg_for, "learner=hcnm", "env=static", *SHORT)
    run_rounds(w, 2, 0)
    path = w.learner.save(tmp_path / "state.json")
    kept = world(cfg_for, "learner=hcnm", "env=static", "learner.restart_temperature=false",
                 *SHORT).learner
    kept.load(path)
    assert kept.t_step == w.learner.t_step > 0
    assert kept.schedule_value() == w.learner.schedule_value() < w.learner.params.kb_t0


@pytest.mark.parametrize("learner", ["hcnm", "hrlm"])
def test_evaluation_follows_the_learned_policy_and_never_an_untried_option(cfg_for,
                                                                           learner):
    picks = {}
    for policy in ("learned", "selection"):
        w = world(cfg_for, f"learner={learner}", f"learner.eval_policy={policy}")
        L = w.learner
        obs = perception(w, far_readings())
        dec = L.act(obs)  # learn from one behaviour (the same one under both policies)
        L.learn(dec, Outcome(3), obs, 0.3, 3)
        node, cond, k = dec.steps[0]
        # the tried option is worse than every untried one by the learned measure
        learned = L.P if learner == "hcnm" else L.Q
        learned[node][cond][:] = 0.45 if learner == "hcnm" else 0.9
        learned[node][cond][k] = 0.1
        L.begin_round(greedy=True)
        picks[policy] = (k, L.act(obs).steps[0][2])
    k, got = picks["learned"]
    assert got == k  # the learned policy still takes it: an untried option is never greedy
    k, got = picks["selection"]
    assert got != k  # the selection rule at zero temperature takes an untried one


def test_single_cnm_error_holds_every_sub_task_term(cfg_for):
    # static obstacle 0.3 m ahead, mover 1.0 m to the left, on a collision heading
    r = Readings((2.0, 0.3, 2.0), (1.0, 2.0, 2.0), 5.0, 0.0, math.pi)
    w = world(cfg_for, "learner=cnm", "env=mixed")
    o, kind = w.learner.orient, w.learner.h.branches[0].error_kind
    e = o.error(kind, r)
    goal = 5.0 / o.d_0
    # its own error weights (conf/orientation/tuned/cnm.yaml), on the sensing thresholds
    # 0.5 m (static) and 1.5 m (movers) its sensing study kept
    assert e == pytest.approx(goal + o.w_obs * (0.5 - 0.3) / (0.5 - 0.1)
                              + o.w_obs * (1.5 - 1.0) / (1.5 - 0.1) + o.w_danger)
    lit = world(cfg_for, "learner=cnm", "env=mixed", "learner.single_error=dynamic")
    assert lit.learner.orient.error(lit.learner.h.branches[0].error_kind, r) == \
        pytest.approx(o.error(DYNAMIC, r))


@pytest.mark.parametrize("learner", ["hcnm", "hrlm"])
def test_final_policy_evaluation_explores_as_learning_ended_and_learns_nothing(cfg_for,
                                                                             learner):
    w = world(cfg_for, f"learner={learner}", "env=static", "learner.eval_policy=final",
              *SHORT)
    run_rounds(w, 2, 0)
    L = w.learner
    ended = L.schedule_value()
    before = {k: [a.copy() for a in v] for k, v in L.arrays().items()}
    decisions = L.decisions
    res = play_round(w, greedy=True)
    assert res.records["round/decisions"] > 0
    explore = L.kt() if learner == "hcnm" else L.epsilon()
    assert explore >= ended > 0  # the final schedule value (or above it while reheated)
    assert L.decisions == decisions and L.schedule_value() == ended
    for k, arrs in L.arrays().items():
        for a, b in zip(arrs, before[k], strict=True):
            np.testing.assert_array_equal(a, b)


def test_a_rounds_leading_path_record_is_each_branchs_largest_path_probability(cfg_for):
    """``round/leading_p/<branch>`` (Figs. 6 and 9's curves, docs/model.md §6): the largest
    Eq. 4 probability in the branch's most visited state, one per branch visited."""
    for learner in ("hcnm", "cnm"):
        res = play_round(world(cfg_for, "env=mixed", f"learner={learner}", "seed=3"))
        leading = {k.rsplit("/", 1)[1]: v for k, v in res.records.items()
                   if k.startswith("round/leading_p/")}
        assert set(leading) == set(res.path_probs) and leading, learner
        for branch, probs in res.path_probs.items():
            assert leading[branch] == max(probs.values()), (learner, branch)
