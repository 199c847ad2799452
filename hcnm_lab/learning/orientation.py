"""The orientation function (Eq. 5) and the per-sub-task error it evaluates.

phi = |tanh(gamma * chi)|, chi = de/dt + zeta * e, e = s(t) - s_d with s_d = 0. phi = 0 is
good, phi -> 1 poor. The paper leaves e open for navigation; docs/model.md §4 fixes it:
e_goal = d_goal / d_0 + w_head * |theta| / pi, plus obstacle terms per sub-task.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING

from hcnm_lab.sensing.sensor import Readings
from hcnm_lab.sensing.states import ALL, DYNAMIC, STATIC, heading_danger

if TYPE_CHECKING:
    from hcnm_lab.engine.sim import Outcome


@dataclass
class Orientation:
    """Eq. 5 with the error of docs/model.md §4.

    Attributes:
        gamma, zeta: Eq. 5's gain and error weight (zeta in 1/s).
        w_head, w_obs, w_danger: Error weights of heading, obstacle proximity, danger.
        d_0: Start-to-goal distance (normalises the goal distance).
        d_m, d_s: Maximum safe and minimum dangerous distances.
        d_m_static: The static obstacles' safe distance (default d_m), the same threshold
            that makes a static sector N.
        d_m_dynamic: The moving obstacles' safe distance (default d_m), the same
            threshold that makes a mover's sector N.
        danger: The theta_d feature as the state space computes it (default: Eq. 23 with
            ``theta_ds``), so the error's danger term is the state's.
    """

    gamma: float
    zeta: float
    w_head: float
    w_obs: float
    w_danger: float
    d_0: float
    d_m: float
    d_s: float
    theta_ds: float = math.radians(60.0)
    d_m_static: float | None = None
    d_m_dynamic: float | None = None
    danger: Callable[[Readings], bool] | None = None

    def __post_init__(self) -> None:
        if self.d_m_static is None:
            self.d_m_static = self.d_m
        if self.d_m_dynamic is None:
            self.d_m_dynamic = self.d_m
        if self.danger is None:
            self.danger = partial(heading_danger, theta_ds=self.theta_ds)

    def error(self, kind: int, r: Readings) -> float:
        """e for sub-task ``kind`` (0 static, 1 dynamic, 2 target, 3 all: every term of
        the three, for the single structure) at readings ``r``."""
        e = r.d_target / self.d_0 + self.w_head * abs(r.theta) / math.pi
        if kind in (STATIC, ALL):
            e += self.w_obs * self._obs(min(r.static), self.d_m_static)
        if kind in (DYNAMIC, ALL):
            e += self.w_obs * self._obs(min(r.dynamic), self.d_m_dynamic)
            if self.danger(r):
                e += self.w_danger
        return e

    def _obs(self, c: float, d_m: float) -> float:
        """e_obs = clip((d_m - c) / (d_m - d_s), 0, 1) for least clearance ``c``."""
        return min(max((d_m - c) / (d_m - self.d_s), 0.0), 1.0)

    def phi(self, e: float, de_dt: float = 0.0) -> float:
        """Eq. 5: |tanh(gamma * (de/dt + zeta * e))|."""
        return abs(math.tanh(self.gamma * (de_dt + self.zeta * e)))

    def outcome(self, e0: float, e1: float, duration: float) -> float:
        """phi(t+1) after a behaviour that took ``duration`` s moved e from e0 to e1."""
        de_dt = (e1 - e0) / duration if duration > 0 else 0.0
        return self.phi(e1, de_dt)

    def reinforcement(self, kind: int, phi0: float, e0: float, outcome: Outcome,
                      after: Readings, duration: float) -> float:
        """delta = phi(t) - phi(t+1) of a behaviour that began at error ``e0`` (``phi0``
        its Eq. 5 value) and ended in ``outcome`` at readings ``after``: phi(t+1) is 1 on
        a collision, 0 on arrival, else Eq. 5 after the behaviour (docs/model.md §4). The
        learners' reinforcement and the Gymnasium reward alike."""
        if outcome.collided:
            phi1 = 1.0
        elif outcome.arrived:
            phi1 = 0.0
        else:
            phi1 = self.outcome(e0, self.error(kind, after), duration)
        return phi0 - phi1
