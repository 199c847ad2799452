"""The SB3 learners: SB3's loop driven by the runner's decisions, their records, state,
reproducibility and errors."""

from __future__ import annotations

import gc
import threading

import numpy as np
import pytest
from hcnm_lab.config.assemble import assemble
from hcnm_lab.core.errors import ConfigError, UserError
from hcnm_lab.runner import play_round

#: Short rounds: a round that times out takes ~300 decisions instead of ~750.
SHORT = "sim.round_time_limit_s=60"


def world(compose_cfg, *overrides):
    return assemble(cfg=compose_cfg("env=static", SHORT, *overrides))[1]


def sb3_threads() -> list[threading.Thread]:
    return [t for t in threading.enumerate() if t.name == "sb3-learn"]


def test_registered_from_the_plugin():
    from hcnm_lab.config.plugins import load_plugins
    from hcnm_lab.core.registry import LEARNERS

    load_plugins()
    for name in ("dqn", "ppo", "a2c", "sb3"):
        assert LEARNERS.get(name).source == "hcnm-lab-sb3"


def test_dqn_stores_every_transition_with_the_reward_the_runner_recorded(compose_cfg):
    """The bridge hands SB3 each decision's reward, in order, with the round's end, and
    the runner executes the action SB3 chose: the replay buffer holds every learning
    transition (the last one reaches SB3 when the next learning round starts), with the
    behaviours executed and the deltas the runner recorded."""
    w = world(compose_cfg, "learner=dqn")
    model = w.learner.model
    first = play_round(w)
    n1 = len(first.decisions)
    assert model.num_timesteps == n1 - 1  # the last transition waits in SB3's reset
    second = play_round(w)
    n2 = len(second.decisions)
    assert model.num_timesteps == n1 + n2 - 1
    buf = model.replay_buffer
    stored = buf.rewards[:n1 + n2 - 1, 0]
    deltas = [d for *_, d in first.decisions + second.decisions][:n1 + n2 - 1]
    np.testing.assert_array_equal(stored, np.asarray(deltas, dtype=np.float32))
    names = w.learner.h.nodes[0].names
    assert len(set(names)) == len(names) == w.learner.model.action_space.n
    done = [names.index(path) for _, _, path, _ in first.decisions + second.decisions]
    np.testing.assert_array_equal(buf.actions[:n1 + n2 - 1, 0, 0], done[:n1 + n2 - 1])
    # round 1 ended at its time limit: stored as a timeout (bootstrapped), not a terminal
    assert first.records["round/success"] == 0.0
    assert buf.dones[n1 - 1, 0] == 1.0 and buf.timeouts[n1 - 1, 0] == 1.0
    assert buf.dones[: n1 - 1, 0].sum() == 0.0
    # the observations are the discrete sub-task states of the gym door
    assert buf.observations[:n1 + n2 - 1].max() < w.learner.observer.space.n
    # epsilon fell with the decisions: SB3's linear schedule over schedule_steps, with the
    # configured (tuned) fraction and final value
    hp, steps = w.learner.params.hyperparams, w.learner.params.schedule_steps
    final, fraction = hp["exploration_final_eps"], hp["exploration_fraction"]
    assert w.learner.schedule_value() == pytest.approx(
        max(final, 1.0 - (1.0 - final) * (n1 + n2 - 1) / (fraction * steps)))


def test_evaluation_rounds_neither_train_nor_reach_sb3s_loop(compose_cfg):
    w = world(compose_cfg, "learner=ppo", "learner.hyperparams.n_steps=64",
              "learner.hyperparams.batch_size=32")
    learner = w.learner
    before = [p.detach().clone() for p in learner.model.policy.parameters()]
    play_round(w)  # > 64 decisions: at least one PPO update
    after = [p.detach().clone() for p in learner.model.policy.parameters()]
    assert any(not np.array_equal(a, b) for a, b in zip(before, after, strict=True))
    steps = learner.model.num_timesteps
    ev = play_round(w, greedy=True)
    assert ev.evaluation and len(ev.decisions) > 0
    assert learner.model.num_timesteps == steps
    for a, b in zip(after, learner.model.policy.parameters(), strict=True):
        assert np.array_equal(a, b.detach())


@pytest.mark.parametrize("learner", ["dqn", "ppo"])
def test_the_same_seed_plays_the_same_rounds_bit_for_bit(compose_cfg, learner):
    def rounds(seed):
        w = world(compose_cfg, f"learner={learner}", f"seed={seed}",
                  "learner.hyperparams.n_steps=64" if learner == "ppo" else
                  "learner.hyperparams.learning_starts=20")
        return [play_round(w) for _ in range(2)]

    a, b, c = rounds(3), rounds(3), rounds(4)
    for x, y in zip(a, b, strict=True):
        assert x.decisions == y.decisions
        np.testing.assert_array_equal(x.trajectory, y.trajectory)
    assert a[0].decisions != c[0].decisions


def test_raw_observations_are_the_gym_doors_readings(compose_cfg):
    w = world(compose_cfg, "learner=ppo", "learner.observation=raw")
    learner = w.learner
    assert learner.observer.space.shape == (10,)
    w.engine.reset()
    obs = w.perceive()
    x = learner.observer(obs)
    r = obs.readings
    np.testing.assert_array_equal(x[:7], np.float32([*r.static, *r.dynamic, r.d_target]))


def test_state_round_trips_and_warm_starts(compose_cfg, tmp_path):
    w = world(compose_cfg, "learner=dqn", "learner.hyperparams.learning_starts=20")
    play_round(w)
    path = w.learner.save(tmp_path / "state.json")
    fresh = world(compose_cfg, "learner=dqn", "seed=9", f"learner.init_from={path}")
    for a, b in zip(w.learner.model.policy.parameters(),
                    fresh.learner.model.policy.parameters(), strict=True):
        assert np.array_equal(a.detach(), b.detach())
    assert fresh.learner.model.num_timesteps == w.learner.model.num_timesteps
    # the schedule goes on from there: epsilon as the saved run had it
    assert fresh.learner.schedule_value() == pytest.approx(w.learner.schedule_value())
    assert fresh.learner.schedule_value() < 1.0
    other = world(compose_cfg, "learner=ppo")
    with pytest.raises(UserError, match="learner.init_from"):
        other.learner.load(path)


def test_a_collected_learner_ends_sb3s_thread(compose_cfg):
    w = world(compose_cfg, "learner=dqn")
    play_round(w)
    (thread,) = [t for t in sb3_threads() if t.is_alive()][-1:]
    del w
    gc.collect()
    thread.join(timeout=10)
    assert not thread.is_alive()


@pytest.mark.parametrize(("override", "message"), [
    ("learner.algorithm=PP0", "learner.algorithm: unknown SB3 algorithm 'PP0' (did you "
                              "mean 'PPO'?); known: A2C, DDPG, DQN, PPO, SAC, TD3"),
    ("+learner.hyperparams.n_step=3", "learner.hyperparams.n_step: PPO takes no such "
                                      "argument (did you mean 'n_steps'?)"),
    ("learner.observation=pixels", "learner.observation: must be 'discrete' or 'raw'; got 'pixels'"),
    ("learner.algorithm=SAC", "learner.algorithm: SAC cannot learn here: The algorithm "
                              "only supports"),
])
def test_bad_configs_say_which_key_in_one_line(compose_cfg, override, message):
    with pytest.raises(ConfigError) as e:
        world(compose_cfg, "learner=sb3", override)
    assert str(e.value).startswith(message)
    assert "\n" not in str(e.value)


@pytest.mark.parametrize("learner", ["dqn", "ppo"])
def test_learning_leaves_nothing_in_the_temporary_folder(compose_cfg, tmp_path, monkeypatch,
                                                         learner):
    """SB3's default logger makes a directory under the temporary folder on every
    ``learn()``; a sweep of hundreds of runs would leave hundreds. The learner gives SB3
    a logger that writes nowhere. (torch keeps one cache folder there, made once, not
    per run; it is not SB3's.)"""
    import tempfile

    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp))
    monkeypatch.delenv("SB3_LOGDIR", raising=False)
    w = world(compose_cfg, f"learner={learner}")
    play_round(w)
    play_round(w)
    assert [p.name for p in tmp.iterdir() if p.name.startswith("SB3-")] == []
