"""hcnm_lab.gym: the Gymnasium door, checked on every registered scene."""

from __future__ import annotations

import math
import re
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from omegaconf import OmegaConf

import hcnm_lab.gym as hgym
from hcnm_lab.config.composition import compose
from hcnm_lab.core.errors import UnknownNameError, UserError

ROOT = Path(__file__).resolve().parent.parent
#: The 1000-obstacle benchmark scene is left out: building it takes most of a minute.
SCENES = [s for s in hgym.scene_names() if s != "scaled"]


def make(scene="static", **kw):
    return gym.make(hgym.ENV_ID, scene=scene, **kw).unwrapped


def corridor(**env):
    """A composed config whose env is a 6 m x 3 m room, start facing the goal."""
    cfg = compose(["tracking=none", "env=static"])
    cfg.env = OmegaConf.create({"name": "corridor", "arena": [6.0, 3.0],
                                "start": {"x": 1.0, "y": 1.5, "heading_deg": 0.0},
                                "goal": {"x": 2.0, "y": 1.5}, "obstacles": [],
                                "dynamic_obstacles": [], **env})
    return cfg


def test_every_app_scene_is_registered():
    on_disk = {p.stem for p in (ROOT / "conf" / "env").glob("*.yaml")}
    assert on_disk <= set(hgym.scene_names())
    assert len(SCENES) >= 4


@pytest.mark.parametrize("observation", hgym.OBSERVATIONS)
@pytest.mark.parametrize("scene", SCENES)
def test_check_env_passes_without_warnings(scene, observation):
    env = make(scene, observation=observation)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("observation", hgym.OBSERVATIONS)
def test_same_seed_same_episode(observation):
    def rollout(seed):
        env = make("mixed", observation=observation, record=True)
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(7)  # the actions, not the env
        out = [np.asarray(obs, dtype=float).ravel()]
        for _ in range(60):
            obs, r, term, trunc, info = env.step(int(rng.integers(env.action_space.n)))
            out.append(np.r_[np.asarray(obs, dtype=float).ravel(), r, term, trunc,
                             info["ticks"]])
            if term or trunc:
                break
        return np.concatenate(out), env.trajectory()

    (a, ta), (b, tb) = rollout(3), rollout(3)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(ta, tb)
    assert len(ta) > 100


def test_discrete_observation_is_subtask_and_state():
    env = make("static")
    obs, info = env.reset(seed=0)
    sub, state = env.decode(obs)
    assert sub == info["subtask"]
    p = env._obs
    assert state == p.states[sub]
    sizes = [env.world.space.size(n) for n in ("static", "dynamic", "target")]
    assert env.observation_space.n == sum(sizes)
    assert env.decode(sum(sizes) - 1) == ("target", sizes[2] - 1)


def test_raw_observation_is_the_sensor_readings():
    env = make("mixed", observation="raw")
    obs, _ = env.reset(seed=0)
    r = env._obs.readings
    want = [*r.static, *r.dynamic, r.d_target, r.theta, r.theta_d or 0.0,
            float(r.theta_d is not None)]
    np.testing.assert_allclose(obs, np.array(want, dtype=np.float32))
    assert obs.dtype == np.float32 and obs.shape == (len(hgym.RAW_FIELDS),)


def test_actions_are_the_distinct_leaf_behaviours():
    env = make("static")
    names = [b.name for b in env.behaviours]
    assert env.action_space.n == len(names) == len(set(b.signature() for b in env.behaviours))
    assert {"a111", "a3", "a211", "a231"} <= set(names)
    assert "a311" not in names  # turns -10 deg and advances 100 mm, as a113 does


def test_reward_is_the_orientation_reinforcement():
    env = make("static")
    env.reset(seed=0)
    before = env._obs
    a3 = [b.name for b in env.behaviours].index("a3")
    _, reward, *_, info = env.step(a3)
    o = env.orientation
    e0 = o.error(before.subtask, before.readings)
    e1 = o.error(before.subtask, env._obs.readings)
    assert not info["collided"]
    assert reward == pytest.approx(o.phi(e0) - o.outcome(e0, e1, info["ticks"] * env.engine.dt))


def test_terminated_on_arrival():
    env = hgym.NavEnv(cfg=corridor())
    env.reset(seed=0)
    a3 = [b.name for b in env.behaviours].index("a3")  # 200 mm straight ahead
    for _ in range(10):
        _, reward, term, trunc, info = env.step(a3)
        if term:
            break
    assert term and not trunc
    assert reward > 0 and info["collisions"] == 0
    assert math.hypot(info["x"] - 2.0, info["y"] - 1.5) <= 0.15
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(a3)


def test_collision_is_punished_and_truncated_at_the_time_limit():
    cfg = corridor(goal={"x": 5.0, "y": 1.5},
                   obstacles=[{"shape": "box", "center": [1.5, 1.5], "size": [0.1, 1.0]}])
    cfg.sim.round_time_limit_s = 5.0
    env = hgym.NavEnv(cfg=cfg)
    env.reset(seed=0)
    a3 = [b.name for b in env.behaviours].index("a3")
    _, reward, term, trunc, info = env.step(a3)  # its face is 0.45 m ahead: 0.2 m on, the clearance is below d_s
    assert info["collided"] and reward < 0 and not (term or trunc)
    steps = 1
    while not (term or trunc):
        _, reward, term, trunc, info = env.step(a3)
        steps += 1
    assert trunc and not term
    assert info["sim_time_s"] == pytest.approx(5.0)
    assert steps > 2


def test_a_polygon_mover_bounds_the_raw_observation_by_its_extent():
    cfg = corridor(goal={"x": 5.0, "y": 1.5},
                   dynamic_obstacles=[{"path": [[3.0, 0.6], [3.0, 2.4]],
                                       "body": {"shape": "box", "size": [0.6, 0.2]}}])
    env = hgym.NavEnv(cfg=cfg, observation="raw")
    # dynamic clearances (entries 3..5) reach down to -(r + the body's reach, 0.316 m)
    low = env.observation_space.low
    assert low[3:6] == pytest.approx([-(0.25 + math.hypot(0.3, 0.1))] * 3)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=True)  # built without gym.make: no spec
    assert [str(w.message) for w in caught] == []


def test_errors_are_one_line():
    with pytest.raises(UnknownNameError, match=r"unknown scene 'statc' \(did you mean "
                                               r"'static'\?\); known: .*static"):
        hgym.NavEnv("statc")
    with pytest.raises(UserError, match="observation: must be one of discrete, raw"):
        hgym.NavEnv("static", observation="pixels")
    env = make("static")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action must be an int"):
        env.step(env.action_space.n)


def test_docs_snippet_trains_an_agent(capsys):
    """docs/gym.md's Q-learner runs its five episodes: it prints one line each and
    leaves a Q-table that learned something (non-zero entries) of the right shape."""
    text = (ROOT / "docs" / "gym.md").read_text()
    code = re.search(r"```python\n(.*?)```", text, re.S).group(1)
    space: dict = {}
    exec(compile(code, "docs/gym.md", "exec"), space)
    lines = capsys.readouterr().out.splitlines()
    assert [ln.split()[0] for ln in lines] == ["0", "1", "2", "3", "4"], lines
    assert all(ln.endswith("collisions") for ln in lines)
    env, q = space["env"], space["q"]
    assert q.shape == (env.observation_space.n, env.action_space.n)
    assert (q != 0).sum() > 10


def test_readme_and_plugin_page_point_to_the_snippet():
    for page in ("README.md", "docs/plugins.md"):
        assert "gym.md" in (ROOT / page).read_text(), page
