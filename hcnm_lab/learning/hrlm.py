"""HRLM: hierarchical SMDP Q-learning (Eq. 3) on the same hierarchy (docs/model.md §5).

Every node holds a Q-table per conditioning state. A behaviour that ran tau ticks earns
the reward r (the same orientation improvement delta as HCNM; ``goal_reward`` on arrival,
``collision_reward`` on a collision), and every entry on its path moves toward
r + g^tau max_a' Q(s', a') at the next decision's Level-1 node (MAXQ-0 style: Level-2
entries from the leaf's return, Level-1 entries from the same return). Exploration is
epsilon-greedy with epsilon_n = max(eps_min, eps_0 * decay^n); a run of collisions in a
row lifts the floor eps_min as HCNM's reheating lifts its temperature floor.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Literal

import numpy as np
from annotated_types import Ge, Interval

from hcnm_lab.core.errors import require
from hcnm_lab.core.registry import LEARNERS
from hcnm_lab.core.schema import LearnerCfg
from hcnm_lab.engine.sim import Outcome
from hcnm_lab.learning.base import Decision, Learner
from hcnm_lab.sensing.states import Perception


@dataclass(kw_only=True)
class HRLMParams(LearnerCfg):
    """HRLM's parameters: each one's type and bounds. Their values are written once, in
    conf/learner/hrlm.yaml (docs/model.md §5's untuned values; here a key missing there is
    an error), and the tuned ones in conf/learner/tuned/hrlm.yaml."""

    alpha: Annotated[float, Interval(gt=0, le=1)]
    discount: Annotated[float, Interval(ge=0, le=1)]
    eps0: Annotated[float, Interval(ge=0, le=1)]
    eps_decay: Annotated[float, Interval(gt=0, le=1)]
    eps_min: Annotated[float, Interval(ge=0, le=1)]
    collision_reheat: Annotated[float, Ge(1)]  # 1 turns the reheating off
    reheat_max: float
    q_init: float
    goal_reward: float
    collision_reward: float
    eval_policy: Annotated[str, Literal["final", "learned", "selection"]]

    def check(self) -> None:
        """The exploration ceiling lies between the floor and 1 (one-line config error)."""
        require("learner.reheat_max", self.eps_min <= self.reheat_max <= 1,
                "must be in [eps_min, 1]")


@LEARNERS.register("hrlm", params=HRLMParams)
class HRLM(Learner):
    """Hierarchical reinforcement learning model: SMDP Q-learning per node."""

    schedule = "epsilon"

    def __init__(self, params: HRLMParams, *args, **kwargs):
        super().__init__(params, *args, **kwargs)
        self.Q = self.node_tables(params.q_init)

    def epsilon(self) -> float:
        """Exploration rate now: the schedule's, at least eps_min * collision_reheat^c (at
        most reheat_max) after c collisions in a row; 0 in evaluation rounds unless
        ``eval_policy: final``."""
        return self.exploration(self.decisions)

    def exploration_rate(self) -> float:
        return max(self.schedule_value(), self.reheated(self.params.eps_min))

    def schedule_value(self) -> float:
        p = self.params
        return max(p.eps_min, p.eps0 * p.eps_decay**self.decisions)

    def choose(self, node: int, cond: int) -> int:
        q = self.Q[node][cond].tolist()
        rng = self.rng
        u, pick = rng.random(), rng.random()  # = rng.random(2), as Python floats: cheaper
        if u < self.epsilon():
            return min(int(pick * len(q)), len(q) - 1)
        top = max(q)
        best = [i for i, v in enumerate(q) if v == top]  # np.flatnonzero(q == q.max())
        return best[min(int(pick * len(best)), len(best) - 1)]

    def policy(self, node: int, cond: int) -> np.ndarray:
        q = self.Q[node][cond]
        eps = self.schedule_value()
        best = q == q.max()
        return (1.0 - eps) * best / best.sum() + eps / len(q)

    def learned(self, node: int, cond: int) -> np.ndarray:
        """The Q-values (the greedy policy is argmax Q)."""
        return self.Q[node][cond]

    def update(self, dec: Decision, delta: float, outcome: Outcome, obs_after: Perception,
               ticks: int) -> None:
        p = self.params
        if outcome.arrived:
            target = p.goal_reward
        else:
            r = p.collision_reward if outcome.collided else delta
            b = self.branch_of(obs_after)
            br = self.h.branches[b]
            s_next = obs_after.states[br.space]
            target = r + p.discount**ticks * float(self.Q[br.root][s_next].max())
        for node, cond, k in dec.steps:
            q = self.Q[node][cond]
            q[k] = (1.0 - p.alpha) * q[k] + p.alpha * target
            self.tried[node][cond][k] = 1.0

    def arrays(self) -> dict[str, list[np.ndarray]]:
        return {"Q": self.Q, "tried": self.tried}
