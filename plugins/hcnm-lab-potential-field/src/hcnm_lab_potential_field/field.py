"""An artificial potential field controller (Khatib 1986) on HCNM's behaviours.

It sees what every learner sees, the three-sector readings (Definitions 4-5), and turns
them into a force in the robot's frame:

* attraction, unit length, toward the target's bearing theta:
  ``F_att = k_att (cos theta, sin theta)``;
* repulsion from each sector (left, front, right; static and dynamic alike) whose
  clearance ``c`` is below the influence distance ``d_0``, along the sector's centre
  bearing ``beta`` and away from it (Khatib's gradient):
  ``F_rep = -k_rep (1/c - 1/d_0) / c^2 (cos beta, sin beta)``;
* a vortex term (De Luca and Oriolo 1994) for the local minimum where the target lies
  straight behind an obstacle and the two forces cancel: the front sector's repulsion,
  turned 90 degrees toward the side with more clearance (left on a tie), is added once
  more.

The force's direction is the turn wanted. The controller then walks the sub-task's
behaviour tree to the leaf whose turn is closest to it (ties: the longer advance when the
front is clear, the shorter one otherwise; then tree order). It never stands still and
never learns: the same readings give the same behaviour in every round.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated

import numpy as np
from annotated_types import Ge, Gt
from hcnm_lab.core.schema import LearnerCfg
from hcnm_lab.engine.sim import Outcome
from hcnm_lab.learning.base import Decision, Learner
from hcnm_lab.sensing.sensor import Readings, wrap_angle
from hcnm_lab.sensing.states import Perception

#: Clearances below this count as this (m): the repulsion stays finite at contact.
MIN_CLEARANCE = 0.01


@dataclass(kw_only=True)
class PotentialFieldParams(LearnerCfg):
    """The controller's gains (the ``learner`` block of ``learner=potential_field``; their
    values are written once, in conf/learner/potential_field.yaml); the
    keys every learner has (``structure``: the tree it walks) come from
    :class:`~hcnm_lab.core.schema.LearnerCfg`.

    Attributes:
        k_att: Gain of the unit attraction toward the target.
        k_rep: Gain of the repulsion (m^2).
        influence: d_0, the clearance (m) beyond which an obstacle does not repel;
            null means the sub-task config's d_m.
        vortex: Add the vortex term that leads round an obstacle ahead.
    """

    name: str
    k_att: Annotated[float, Ge(0)]
    k_rep: Annotated[float, Ge(0)]
    influence: Annotated[float | None, Gt(0)]
    vortex: bool


class PotentialField(Learner):
    """Artificial potential field on the behaviour tree; see the module docstring."""

    schedule = "temperature"

    def __init__(self, params: PotentialFieldParams, *args, **kwargs):
        super().__init__(params, *args, **kwargs)
        d0 = params.influence if params.influence is not None else self.space.d_m
        self.d0 = float(d0)
        cfg = self.space.cfg
        side = math.radians((cfg.front_half_deg + cfg.side_deg) / 2.0)
        self.bearings = (side, 0.0, -side)  # centres of the left, front, right sectors
        #: Times each child was chosen per node and conditioning state (the policy it
        #: shows in records and Eq. 4 path probabilities).
        self.counts = [np.zeros((n.n_cond, len(n.names))) for n in self.h.nodes]
        self._plan: list[int] = []

    # -- the field -----------------------------------------------------------------------
    def force(self, r: Readings) -> tuple[float, float]:
        """The field's force (robot frame, x ahead, y to the left) at readings ``r``."""
        p = self.params
        fx, fy = p.k_att * math.cos(r.theta), p.k_att * math.sin(r.theta)
        front = 0.0
        for clear in (r.static, r.dynamic):
            for i, (c, beta) in enumerate(zip(clear, self.bearings, strict=True)):
                if c >= self.d0:
                    continue
                c = max(c, MIN_CLEARANCE)
                mag = p.k_rep * (1.0 / c - 1.0 / self.d0) / (c * c)
                fx -= mag * math.cos(beta)
                fy -= mag * math.sin(beta)
                if i == 1:
                    front += mag
        if p.vortex and front > 0.0:
            left = min(r.static[0], r.dynamic[0])
            right = min(r.static[2], r.dynamic[2])
            fy += front if left >= right else -front
        return fx, fy

    def desired_turn(self, r: Readings) -> float:
        """The force's bearing in the robot's frame, radians (positive: left)."""
        fx, fy = self.force(r)
        return math.atan2(fy, fx)

    def plan(self, obs: Perception) -> list[int]:
        """Child indices from the branch's Level-1 node down to the leaf to execute."""
        want = math.degrees(self.desired_turn(obs.readings))
        front_clear = min(obs.readings.static[1], obs.readings.dynamic[1]) >= self.d0
        best, best_key = None, None
        for order, (_, steps) in enumerate(self.h.paths(self.branch_of(obs))):
            node, k = steps[-1]
            leaf = self.h.nodes[node].leaves[k]
            if leaf.stand_still:
                continue
            miss = abs(math.degrees(wrap_angle(math.radians(want - leaf.turn_deg))))
            reach = -leaf.advance_mm if front_clear else leaf.advance_mm
            key = (round(miss, 9), reach, order)
            if best_key is None or key < best_key:
                best, best_key = [k for _, k in steps], key
        if best is None:
            raise ValueError("potential_field: the behaviour tree has no moving leaf")
        return best

    # -- the Learner interface -----------------------------------------------------------
    def act(self, obs: Perception) -> Decision:
        """The field's behaviour for ``obs``, as a path through the sub-task's tree."""
        self._plan = self.plan(obs)
        dec = super().act(obs)
        for node, cond, k in dec.steps:
            self.counts[node][cond, k] += 1
        return dec

    def choose(self, node: int, cond: int) -> int:
        """The next child of the path :meth:`act` planned."""
        return self._plan.pop(0)

    def update(self, dec: Decision, delta: float, outcome: Outcome, obs_after: Perception,
               ticks: int) -> None:
        """Nothing: a potential field does not learn."""

    def policy(self, node: int, cond: int) -> np.ndarray:
        """How often each child was chosen at (node, cond) so far (uniform if never)."""
        c = self.counts[node][cond]
        total = c.sum()
        return c / total if total else np.full(len(c), 1.0 / len(c))

    def schedule_value(self) -> float:
        """0: it never explores."""
        return 0.0

    def arrays(self) -> dict[str, list[np.ndarray]]:
        """The choice counts (its only state)."""
        return {"counts": self.counts}
