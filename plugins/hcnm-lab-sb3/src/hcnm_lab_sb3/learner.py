"""Stable-Baselines3's deep RL algorithms as HCNM Lab learners (``learner=dqn``,
``learner=ppo``, ``learner=a2c``; any other by ``learner=sb3 learner.algorithm=<Name>``).

What the learner is, in the project's terms:

* **Actions**: the single structure's node (docs/model.md §5): one choice among every
  distinct leaf behaviour of the behaviour table (Table I), as ``hcnm_lab/Nav-v0``'s
  ``Discrete(n)`` action space. A decision is one leaf behaviour, several 0.1 s ticks.
* **Observation** (``observation``): ``discrete``, the sub-task the rule set chooses and
  that sub-task's state (what HCNM and HRLM see), one-hot to the network; or ``raw``,
  the ten sensor readings as a ``Box`` (:class:`hcnm_lab.gym.Observer`, the gym door's
  own encoding).
* **Reward** (``reward``): ``orientation``, HCNM's reinforcement delta = phi(t) - phi(t+1)
  (Eq. 5) with the error of the sub-task chosen for the observation, the gym door's
  reward; or ``single``, the same delta with the single CNM's error over every sub-task
  (``single_error``).
* **Episodes**: a round is an episode: it ends on arrival (terminated) or at the round's
  time limit (truncated; SB3 bootstraps it); a collision ends it only under
  ``sim.recovery=end`` (terminated).
* **Training**: SB3's own ``learn()`` loop, unchanged, driven by the runner's decisions
  (:mod:`hcnm_lab_sb3.bridge`). Its schedules (DQN's epsilon, learning-rate schedules)
  run over ``schedule_steps`` decisions, then hold their final values; the learning never
  stops on its own. Evaluation rounds do not train: ``eval_policy: final`` acts as at the
  end of learning (DQN: epsilon-greedy at its final epsilon; PPO, A2C: sampling the
  policy), ``selection`` takes the most likely action (SB3's ``deterministic=True``).
* **Randomness**: SB3's ``seed`` is drawn from the learner's generator; torch runs on the
  CPU with ``torch_threads`` threads. A run reproduces bit for bit on one machine; torch's
  CPU kernels may round differently on another CPU, so this learner has no golden digests.
* **State**: ``learner_state.json`` holds the policy's parameters (``init_from`` loads
  them, a warm start: the optimizer, the replay buffer and the rollout are not saved).
"""

from __future__ import annotations

import difflib
import inspect
import weakref
from dataclasses import dataclass
from typing import Annotated, Any, Literal

import numpy as np
from annotated_types import Ge, Gt
from hcnm_lab.core.errors import ConfigError, require
from hcnm_lab.core.schema import LearnerCfg
from hcnm_lab.engine.sim import Outcome
from hcnm_lab.learning.base import Decision, Learner
from hcnm_lab.sensing.states import Perception

#: Constructor arguments the learner sets itself (not ``hyperparams``).
RESERVED = ("policy", "env", "seed", "device", "verbose", "tensorboard_log",
            "_init_setup_model", "stats_window_size")
#: ``policy_kwargs.activation_fn`` by name, as rl-zoo writes it.
ACTIVATIONS = ("tanh", "relu", "elu", "leaky_relu")


def algorithm_class(name: str) -> type:
    """SB3's (or sb3-contrib's, when installed) algorithm class called ``name``, e.g.
    ``DQN``. Whether it acts on a ``Discrete`` action space SB3 says when the learner
    is built (:class:`Sb3Learner`).

    Raises:
        ConfigError: No such algorithm (one line with the known names).
    """
    known = algorithms()
    if name in known:
        return known[name]
    close = difflib.get_close_matches(name, list(known), n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    raise ConfigError("learner.algorithm",
                      f"unknown SB3 algorithm {name!r}{hint}; known: {', '.join(known)}")


def algorithms() -> dict[str, type]:
    """SB3's algorithm classes (and sb3-contrib's, when installed), by name."""
    import stable_baselines3
    from stable_baselines3.common.base_class import BaseAlgorithm

    modules = [stable_baselines3]
    try:
        import sb3_contrib

        modules.append(sb3_contrib)
    except ModuleNotFoundError:
        pass
    out = {}
    for m in modules:
        for n in sorted(dir(m)):
            cls = getattr(m, n)
            if isinstance(cls, type) and issubclass(cls, BaseAlgorithm):
                out[n] = cls
    return out


@dataclass(kw_only=True)
class Sb3Params(LearnerCfg):
    """An SB3 learner's parameters (the ``learner`` block): each one's type and bounds;
    their values are written once, in conf/learner/dqn.yaml, ppo.yaml, a2c.yaml and
    sb3.yaml (a key missing there is an error).

    Attributes:
        algorithm: SB3's class name: ``DQN``, ``PPO``, ``A2C`` or an sb3-contrib one.
        policy: SB3's policy name (``MlpPolicy``).
        observation: ``discrete`` (the sub-task state) or ``raw`` (ten readings).
        reward: ``orientation`` (the chosen sub-task's Eq. 5 delta, the gym door's) or
            ``single`` (the single CNM's error over every sub-task).
        schedule_steps: Decisions over which SB3's schedules run (its
            ``total_timesteps``); past them they hold their final values.
        hyperparams: The algorithm's constructor arguments (``learning_rate``,
            ``buffer_size``, ``n_steps``, ``policy_kwargs`` with ``net_arch`` and an
            ``activation_fn`` by name, ...).
        eval_policy: ``final`` (as at the end of learning) or ``selection`` (the most
            likely action).
        torch_threads: torch's intra-op threads (1: sweeps run one job per core).
    """

    name: str
    structure: Annotated[str, Literal["single"]]
    algorithm: str
    policy: str
    observation: Annotated[str, Literal["discrete", "raw"]]
    reward: Annotated[str, Literal["orientation", "single"]]
    schedule_steps: Annotated[int, Gt(0)]
    hyperparams: dict[str, Any]
    eval_policy: Annotated[str, Literal["final", "selection"]]
    torch_threads: Annotated[int, Ge(1)]

    def check(self) -> None:
        """The algorithm exists and takes every ``hyperparams`` key (one-line errors)."""
        cls = algorithm_class(self.algorithm)
        takes = [n for n in inspect.signature(cls.__init__).parameters
                 if n not in ("self", *RESERVED)]
        for key in self.hyperparams:
            if key not in takes:
                close = difflib.get_close_matches(str(key), takes, n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise ConfigError(f"learner.hyperparams.{key}",
                                  f"{self.algorithm} takes no such argument{hint}; it takes "
                                  f"{', '.join(takes)}")
        act = (self.hyperparams.get("policy_kwargs") or {}).get("activation_fn")
        require("learner.hyperparams.policy_kwargs.activation_fn",
                act is None or act in ACTIVATIONS, f"must be one of {', '.join(ACTIVATIONS)}; "
                f"got {act!r}")


def _constructor_args(params: Sb3Params) -> dict[str, Any]:
    """``hyperparams`` as the algorithm's keyword arguments (an activation by name
    becomes torch's class)."""
    import torch

    args = dict(params.hyperparams)
    pk = dict(args.get("policy_kwargs") or {})
    if "activation_fn" in pk:
        pk["activation_fn"] = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU,
                               "elu": torch.nn.ELU,
                               "leaky_relu": torch.nn.LeakyReLU}[pk["activation_fn"]]
    if pk:
        args["policy_kwargs"] = pk
    return args


class Sb3Learner(Learner):
    """An SB3 algorithm choosing leaf behaviours; see the module docstring."""

    def __init__(self, params: Sb3Params, *args, **kwargs):
        super().__init__(params, *args, **kwargs)
        import torch
        from gymnasium import spaces
        from hcnm_lab.gym import Observer
        from stable_baselines3.common.logger import Logger

        from hcnm_lab_sb3.bridge import Bridge

        if self.h.structure != "single":
            raise ConfigError("learner.structure", "must be single for an SB3 learner")
        torch.set_num_threads(params.torch_threads)
        self.observer = Observer(params.observation, self.space)
        n = len(self.h.nodes[0].leaves)
        self.bridge = Bridge(self.observer.space, spaces.Discrete(n))
        cls = algorithm_class(params.algorithm)
        seed = int(self.rng.integers(2**31 - 1))
        try:
            self.model = cls(params.policy, self.bridge, seed=seed, device="cpu", verbose=0,
                             **_constructor_args(params))
        except AssertionError as e:  # SB3's check of the spaces
            raise ConfigError("learner.algorithm",
                              f"{params.algorithm} cannot learn here: "
                              f"{str(e).splitlines()[0]}") from None
        # SB3 records its diagnostics through a logger that, unless given one, makes a
        # directory under the system's temporary folder on every learn(); the runner
        # records rounds itself, so this logger writes nowhere and makes nothing.
        self.model.set_logger(Logger(folder=None, output_formats=[]))
        self.off_policy = hasattr(self.model, "replay_buffer")
        self.schedule = "epsilon" if hasattr(self.model, "exploration_rate") else "learning_rate"
        _schedule_over(self.model, params.schedule_steps)
        self._started = False
        self._first = True
        self._action = 0
        self._kind = 0
        #: The last observation seen in each conditioning state (the policy it records).
        self._seen: dict[int, Any] = {}

    # -- acting ----------------------------------------------------------------------
    def act(self, obs: Perception) -> Decision:
        """SB3's choice for ``obs`` (through its own loop while learning)."""
        x = self.observer(obs)
        self._seen[obs.states[self.h.branches[0].space]] = x
        self._kind = obs.subtask if self.params.reward == "orientation" else \
            self.h.branches[0].error_kind
        if self.greedy:
            self._action = self._evaluate(x)
        else:
            if not self._started:
                self._start()
            if self._first:
                self.bridge.first(x)
                self._first = False
            self._action = self.bridge.action()
        dec = super().act(obs)
        dec.e0 = self.orient.error(self._kind, obs.readings)
        dec.phi0 = self.orient.phi(dec.e0)
        return dec

    def _start(self) -> None:
        model, bridge = self.model, self.bridge
        bridge.start(lambda: model.learn(total_timesteps=2**62, reset_num_timesteps=False))
        weakref.finalize(self, bridge.stop)
        self._started = True

    def _evaluate(self, x: Any) -> int:
        """An evaluation round's action (``eval_policy``): ``final`` is DQN's
        epsilon-greedy at its final epsilon (drawn from the learner's generator) or a
        sample of PPO's and A2C's policy; ``selection`` the likeliest action."""
        if self.params.eval_policy == "final" and self.off_policy:
            if self.rng.random() < float(self.model.exploration_rate):
                return int(self.rng.integers(self.model.action_space.n))
            sample = False  # else its greedy action
        else:
            sample = self.params.eval_policy == "final"
        action, _ = self.model.predict(x, deterministic=not sample)
        return int(action)

    def choose(self, node: int, cond: int) -> int:
        return self._action

    def reinforcement(self, dec: Decision, outcome: Outcome, obs_after: Perception,
                      duration_s: float) -> float:
        """delta of Eq. 5 with the error ``reward`` names (see the module docstring)."""
        return self.orient.reinforcement(self._kind, dec.phi0, dec.e0, outcome,
                                         obs_after.readings, duration_s)

    def update(self, dec: Decision, delta: float, outcome: Outcome, obs_after: Perception,
               ticks: int) -> None:
        """Hand the transition to SB3's loop (which stores it and trains as it does)."""
        terminated = bool(outcome.arrived or outcome.ended)
        truncated = bool(outcome.timed_out and not terminated)
        self.bridge.transition(self.observer(obs_after), delta, terminated, truncated)
        self._first = terminated or truncated

    # -- records -----------------------------------------------------------------------
    def policy(self, node: int, cond: int) -> np.ndarray:
        """The action probabilities at the last observation seen in state ``cond``
        (DQN: epsilon-greedy over its Q-values; PPO, A2C: the policy's); uniform if the
        state was never seen."""
        n = self.model.action_space.n
        x = self._seen.get(cond)
        if x is None:
            return np.full(n, 1.0 / n)
        import torch

        pol = self.model.policy
        obs, _ = pol.obs_to_tensor(x)
        with torch.no_grad():
            if self.off_policy:
                q = pol.q_net(obs)[0].numpy()
                best = q == q.max()
                eps = float(self.model.exploration_rate)
                return (1.0 - eps) * best / best.sum() + eps / n
            return pol.get_distribution(obs).distribution.probs[0].numpy().astype(float)

    def schedule_value(self) -> float:
        """DQN's epsilon now, or the learning rate now."""
        m = self.model
        if self.schedule == "epsilon":
            return float(m.exploration_rate)
        return float(m.lr_schedule(m._current_progress_remaining))

    def learned(self, node: int, cond: int) -> np.ndarray:
        raise NotImplementedError("an SB3 learner has no eval_policy: learned")

    # -- state -------------------------------------------------------------------------
    def arrays(self) -> dict[str, list[np.ndarray]]:
        """The policy's parameters, as arrays sharing the tensors' memory (so loading a
        state writes into the network)."""
        return {"policy": [p.detach().numpy() for p in self.model.policy.parameters()]}

    def scalars(self) -> dict[str, float]:
        return {"decisions": self.decisions, "num_timesteps": int(self.model.num_timesteps)}

    def warm_start(self, scalars: dict[str, float]) -> None:
        """Go on from the saved decisions (the schedules too: SB3's ``num_timesteps``)."""
        super().warm_start(scalars)
        m = self.model
        m.num_timesteps = int(scalars.get("num_timesteps", 0))
        m._update_current_progress_remaining(m.num_timesteps, 0)
        if hasattr(m, "exploration_schedule"):
            m.exploration_rate = m.exploration_schedule(m._current_progress_remaining)


def _schedule_over(model: Any, steps: int) -> None:
    """Make SB3's progress (1 down to 0, what its schedules read) run over ``steps``
    decisions and then hold at 0, instead of over ``learn()``'s ``total_timesteps``
    (here unbounded: learning goes on as long as rounds do)."""
    def progress(num_timesteps: int, total_timesteps: int) -> None:
        model._current_progress_remaining = max(0.0, 1.0 - num_timesteps / steps)

    model._update_current_progress_remaining = progress
    progress(model.num_timesteps, steps)
    if hasattr(model, "exploration_schedule"):
        model.exploration_rate = model.exploration_schedule(model._current_progress_remaining)

