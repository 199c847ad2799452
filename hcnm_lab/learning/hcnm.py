"""HCNM (Sec. 3) and the single-structure CNM (Sec. 4.2.2): operant-conditioning
automata with orientation, value memory and simulated-annealing selection.

Each node keeps, per conditioning state, a probability vector P over its children
(initially 1/r) and a value vector V (Def. 3). After a behaviour, every node on its path
gets the operant update L (Boltzmann or linear) with delta = phi(t) - phi(t+1); the leaf's
value smooths delta (Eqs. 10-11) and each parent's entry is the max of its child node's
values (Eq. 12). Selection is the Metropolis criterion (Eq. 8) under isometric cooling,
floored at ``t_min``; a run of collisions in a row lifts the floor (``collision_reheat``,
an addition to the paper: see conf/learner/base/cognitive.yaml).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Literal

import numpy as np
from annotated_types import Ge, Gt, Interval, Lt

from hcnm_lab.core.errors import require
from hcnm_lab.core.registry import LEARNERS
from hcnm_lab.core.schema import LearnerCfg
from hcnm_lab.engine.sim import Outcome
from hcnm_lab.learning.base import Decision, Learner
from hcnm_lab.learning.operant import (
    Uniforms,
    boltzmann_update,
    linear_update,
    metropolis_choice,
    temperature,
)
from hcnm_lab.sensing.states import Perception


@dataclass(kw_only=True)
class HCNMParams(LearnerCfg):
    """HCNM's parameters (docs/model.md §4): each one's type and bounds. Their values are
    written once, in conf/learner/base/cognitive.yaml (the untuned ones: the paper's values,
    the model's starting values, additions off; here a key missing there is an error), and
    the tuned ones in conf/learner/tuned/hcnm.yaml.

    ``eval_policy``: how evaluation rounds choose; ``carry``: what a warm start keeps.
    ``mover_cooling``: lambda in a scene with a mover (null: ``cooling`` everywhere); the
    paper raises lambda to 0.95 when the mover is added ("the robot needs to explore
    more", Sec. 4.2.2), and ``learner.mover_cooling=0.95`` is that reading.
    """

    update: Annotated[str, Literal["boltzmann", "linear"]]
    kb_t0: Annotated[float, Gt(0)]
    cooling: Annotated[float, Interval(gt=0, le=1)]
    mover_cooling: Annotated[float | None, Interval(gt=0, le=1)]
    steps_per_temperature: Annotated[int, Ge(1)]
    t_min: Annotated[float, Gt(0)]
    collision_reheat: Annotated[float, Ge(1)]  # 1 turns the reheating off
    reheat_max: float
    p_min: Annotated[float, Gt(0)]
    p_max: Annotated[float, Lt(1)]
    beta: Annotated[float, Interval(gt=0, le=1)]
    v_init: float
    eta: Annotated[float, Interval(gt=0, le=1)]
    delta_scale: Annotated[float, Gt(0)]
    eval_policy: Annotated[str, Literal["final", "learned", "selection"]]
    carry: Annotated[str, Literal["both", "P", "V"]]
    restart_temperature: bool

    def check(self) -> None:
        """The bounds that relate one value to another, as one-line config errors."""
        require("learner.t_min", self.t_min <= self.kb_t0, "must be in (0, kb_t0]")
        require("learner.reheat_max", self.reheat_max >= self.t_min, "must be >= t_min")
        require("learner.p_min", self.p_min < self.p_max, "need 0 < p_min < p_max < 1")


@dataclass(kw_only=True)
class CNMParams(HCNMParams):
    """The single-structure CNM: HCNM's parameters; conf/learner/cnm.yaml gives it
    ``structure: single``."""


@LEARNERS.register("hcnm", params=HCNMParams)
class HCNM(Learner):
    """The hierarchical cognitive navigation model."""

    schedule = "temperature"

    def __init__(self, params: HCNMParams, *args, **kwargs):
        super().__init__(params, *args, **kwargs)
        sizes = {len(n.names) for n in self.h.nodes}
        require("learner.p_min", max(sizes) * params.p_min <= 1 <= min(sizes) * params.p_max,
                f"no distribution over {min(sizes)} to {max(sizes)} behaviours fits in "
                f"[p_min, p_max] = [{params.p_min}, {params.p_max}]; need p_min <= "
                f"{1 / max(sizes):.4g} and p_max >= {1 / min(sizes):.4g}")
        self.P = [np.full((n.n_cond, len(n.names)), 1.0 / len(n.names)) for n in self.h.nodes]
        self.V = self.node_tables(params.v_init)
        self.t_step = 0
        self._u = Uniforms(self.rng)  # Metropolis' two draws per choice, in rng's order
        self._walk_kt = 0.0

    def kt(self) -> float:
        """K_B T now: lambda^n T_0, floored at t_min; during a run of c collisions in a row
        the floor is t_min * collision_reheat^c, at most reheat_max; 0 in evaluation
        rounds unless ``eval_policy: final``. (``learner/temperature`` records the
        schedule without that lift.)"""
        return self.exploration(self.t_step)

    def exploration_rate(self) -> float:
        p = self.params
        return temperature(p.kb_t0, p.cooling, self.t_step, max(p.t_min, self.reheated(p.t_min)))

    def schedule_value(self) -> float:
        p = self.params
        return temperature(p.kb_t0, p.cooling, self.t_step, p.t_min)

    def choose(self, node: int, cond: int) -> int:
        """Eq. 8 at the temperature of this walk down the hierarchy (:meth:`act`)."""
        return metropolis_choice(self.V[node][cond], self.P[node][cond], self._walk_kt,
                                 *self._u.pair())

    def policy(self, node: int, cond: int) -> np.ndarray:
        return self.P[node][cond]

    def learned(self, node: int, cond: int) -> np.ndarray:
        """The operant probabilities P (Eq. 4; Theorem 1: the optimal path's tends to
        p_max)."""
        return self.P[node][cond]

    def act(self, obs: Perception) -> Decision:
        self._walk_kt = self.kt()  # one temperature for every level of the walk
        dec = super().act(obs)
        if not self.greedy and self.decisions % self.params.steps_per_temperature == 0:
            self.t_step += 1  # SA Step 5: cool after n decisions at this temperature
        return dec

    def update(self, dec: Decision, delta: float, outcome: Outcome, obs_after: Perception,
               ticks: int) -> None:
        p = self.params
        kt = self.kt()
        # Operant update L on every node of the path (Eqs. 7-8).
        for node, cond, k in dec.steps:
            row = self.P[node][cond]
            if p.update == "boltzmann":
                boltzmann_update(row, k, delta, kt, p.p_min, p.p_max, out=row)
            else:
                self.P[node][cond] = linear_update(row, k, delta, p.eta, p.delta_scale,
                                                   p.p_min, p.p_max)
        # Value memory: the leaf smooths delta (Eqs. 10-11), parents take the max (Eq. 12).
        node, cond, k = dec.steps[-1]
        v, tried = self.V[node], self.tried[node]
        v[cond, k] = delta if not tried[cond, k] else v[cond, k] + p.beta * (delta - v[cond, k])
        tried[cond, k] = 1.0
        for (pnode, pcond, pk), (cnode, ccond, _) in zip(dec.steps[-2::-1], dec.steps[:0:-1],
                                                        strict=True):
            self.V[pnode][pcond, pk] = max(self.V[cnode][ccond].tolist())  # = .max()
            self.tried[pnode][pcond, pk] = 1.0

    def arrays(self) -> dict[str, list[np.ndarray]]:
        return {"P": self.P, "V": self.V, "tried": self.tried}

    def scalars(self) -> dict[str, float]:
        return {"decisions": self.decisions, "t_step": self.t_step}

    def warm_start(self, scalars: dict[str, float]) -> None:
        """After loading a saved state: keep what ``carry`` says (P, V or both; what is
        not kept starts afresh) and restart the temperature at T_0 with this run's
        lambda (the paper's transfer from the static to the dynamic scene), or keep the
        saved schedule position (``restart_temperature: false``)."""
        p = self.params
        if p.carry == "P":
            for v, t in zip(self.V, self.tried, strict=True):
                v[...] = p.v_init
                t[...] = 0.0
        elif p.carry == "V":
            for row in self.P:
                row[...] = 1.0 / row.shape[1]
        if p.restart_temperature:
            self.decisions = self.t_step = 0
        else:
            self.decisions = int(scalars.get("decisions", 0))
            self.t_step = int(scalars.get("t_step", 0))


@LEARNERS.register("cnm", params=CNMParams)
class SingleCNM(HCNM):
    """The single-structure cognitive model: one node over all leaf behaviours."""

