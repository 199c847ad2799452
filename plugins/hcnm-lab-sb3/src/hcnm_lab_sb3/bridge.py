"""SB3's own training loop, driven one decision at a time by HCNM Lab's runner.

Stable-Baselines3 owns its loop: ``model.learn()`` asks an environment for
observations, and between steps it fills its buffers, trains, updates target networks
and its exploration schedule. HCNM Lab's runner owns its loop too: it perceives, asks
the learner for a behaviour, executes it and tells the learner how it went. The
:class:`Bridge` joins them without rewriting SB3's loop: ``model.learn()`` runs in a
thread of its own on a :class:`Bridge` environment whose ``reset`` and ``step`` wait for
what the runner hands over, and hand back the action SB3 chose.

The two threads never run at once: each hands over and waits (a strict ping-pong
through two queues), so a run is as deterministic as a single thread would be. Every
algorithm SB3 trains on a ``Discrete`` action space (DQN, PPO, A2C, sb3-contrib's)
works unchanged, with its own rollouts, replay, ``learning_starts``, ``train_freq``,
bootstrapping on a time limit (``TimeLimit.truncated``) and GAE.

Order of hand-overs in a learning round (``obs_k`` the observation before decision k):

    runner                          SB3 thread (model.learn)
    first(obs_0)            ->      reset() returns obs_0; the policy picks a_0
    action() <- a_0         <-      step(a_0) waits
    transition(obs_1, r_0)  ->      step returns; SB3 stores, maybe trains; picks a_1
    action() <- a_1         <-      step(a_1) waits
    ...
    transition(obs_n, r, done) ->   step returns done; the vector env calls reset(),
                                    which waits for the next round's first()

A failure in the SB3 thread is handed to the runner and raised there; :meth:`Bridge.stop`
(called when the learner is collected) ends the thread.
"""

from __future__ import annotations

import queue
import threading
from typing import Any

import gymnasium

#: How long the runner waits for SB3 to choose (s): a choice takes milliseconds, a PPO
#: update at the end of a rollout seconds; past this the thread is taken as hung.
WAIT_S = 600.0


class Stopped(Exception):
    """Raised inside SB3's loop to end it (:meth:`Bridge.stop`)."""


class Bridge(gymnasium.Env):
    """An environment whose steps are played elsewhere (see the module docstring).

    Args:
        observation_space: What the learner observes.
        action_space: ``Discrete(n)`` over the leaf behaviours.
    """

    metadata = {"render_modes": []}

    def __init__(self, observation_space: gymnasium.Space, action_space: gymnasium.Space):
        self.observation_space = observation_space
        self.action_space = action_space
        self._to_sb3: queue.SimpleQueue = queue.SimpleQueue()
        self._to_runner: queue.SimpleQueue = queue.SimpleQueue()
        self._thread: threading.Thread | None = None

    # -- SB3's side ------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Wait for a round's first observation."""
        super().reset(seed=seed)
        kind, *rest = self._to_sb3.get()
        if kind != "first":
            raise Stopped if kind == "stop" else RuntimeError(f"bridge: {kind} at reset")
        return rest[0], {}

    def step(self, action):
        """Hand ``action`` to the runner and wait for how it went."""
        self._to_runner.put(("action", int(action)))
        kind, *rest = self._to_sb3.get()
        if kind != "transition":
            raise Stopped if kind == "stop" else RuntimeError(f"bridge: {kind} at step")
        obs, reward, terminated, truncated = rest
        return obs, reward, terminated, truncated, {}

    # -- the runner's side -----------------------------------------------------------
    def start(self, learn: Any) -> None:
        """Run ``learn()`` (SB3's ``model.learn`` with this env) in a daemon thread."""
        def main() -> None:
            try:
                learn()
            except Stopped:
                return
            except BaseException as e:  # noqa: BLE001 (handed to the runner, raised there)
                self._to_runner.put(("error", e))
                return
            self._to_runner.put(("error", RuntimeError(
                "SB3's learn() returned: its total_timesteps were all used")))

        self._thread = threading.Thread(target=main, name="sb3-learn", daemon=True)
        self._thread.start()

    def first(self, obs: Any) -> None:
        """A learning round's first observation."""
        self._to_sb3.put(("first", obs))

    def transition(self, obs: Any, reward: float, terminated: bool, truncated: bool) -> None:
        """How the last action went: the next observation, its reward, the ends."""
        self._to_sb3.put(("transition", obs, float(reward), bool(terminated), bool(truncated)))

    def action(self) -> int:
        """The action SB3 chose (raises what SB3's thread raised)."""
        try:
            kind, value = self._to_runner.get(timeout=WAIT_S)
        except queue.Empty:
            raise RuntimeError(f"SB3 chose no action within {WAIT_S:.0f} s") from None
        if kind == "error":
            raise value
        return value

    def stop(self) -> None:
        """End SB3's thread (it raises :class:`Stopped` where it waits)."""
        self._to_sb3.put(("stop",))
