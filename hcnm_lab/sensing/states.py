"""Discrete states and sub-task selection (docs/model.md §2-3; Eqs. 20-24, Sec. 4.1.2).

Readings become discrete features (N/F per sector, target near/far, theta zero/left/right,
theta_d danger/safe; with ``subtasks.static_levels: 3`` the static sectors F/N/VN); a
rule set chooses the sub-task; each sub-task's state space S1, S2, S3 encodes its
features as one integer (mixed radix).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from hcnm_lab.core.registry import SUBTASK_RULES
from hcnm_lab.core.schema import SubtasksCfg
from hcnm_lab.sensing.sensor import Readings

#: Sub-task names, in the paper's order (S1, S2, S3).
SUBTASKS = ("static", "dynamic", "target")
STATIC, DYNAMIC, TARGET = 0, 1, 2
#: The error kind of a structure that serves every sub-task at once (the single CNM):
#: every term of the three sub-task errors (docs/model.md §5).
ALL = 3

#: The static sector features, graded F / N (/ VN) by ``subtasks.static_levels``.
STATIC_SECTORS = ("s_l", "s_f", "s_r")
#: Words for a static sector's level: F far, N near, VN very near.
SECTOR_WORDS = ("F", "N", "VN")

#: Feature names, in encoding order, of each state space; ``all`` is the single CNM's.
STATE_FEATURES = {
    "static": ("s_l", "s_f", "s_r", "tar", "theta"),  # S1, Eq. 20
    "dynamic": ("s_l", "s_f", "s_r", "d_l", "d_f", "d_r", "theta_d"),  # S2, Eq. 22
    "target": ("tar", "theta"),  # S3, Eq. 24
    "all": ("s_l", "s_f", "s_r", "d_l", "d_f", "d_r", "theta_d", "tar", "theta"),
}
#: Every feature, in the order of :meth:`StateSpace.features`' dict.
FEATURES = STATE_FEATURES["all"]


@SUBTASK_RULES.register("priority")
def priority_rule(f: dict[str, int]) -> int:
    """Sec. 4.1.2: a near mover -> dynamic avoidance; else a near static obstacle ->
    static avoidance; else tending to target. (A static sector at N or VN is near.)"""
    if f["d_l"] or f["d_f"] or f["d_r"]:
        return DYNAMIC
    if f["s_l"] or f["s_f"] or f["s_r"]:
        return STATIC
    return TARGET


@dataclass(slots=True)
class Perception:
    """One decision's view: readings, discrete features, the chosen sub-task, and the
    state in every space (``features`` and ``states`` are read-only: shared by every
    perception of the same features)."""

    readings: Readings
    features: Mapping[str, int]
    subtask: int
    states: Mapping[str, int]

    def __reduce__(self):
        # pickled and copied with plain dicts (a read-only view does neither)
        return _perception, (self.readings, dict(self.features), self.subtask,
                             dict(self.states))


def _perception(readings: Readings, features: dict[str, int], subtask: int,
                states: dict[str, int]) -> Perception:
    """A :class:`Perception` from its pickled parts, its mappings read-only again."""
    return Perception(readings, MappingProxyType(features), subtask, MappingProxyType(states))


def encode(f: dict[str, int], names: tuple[str, ...], sizes: dict[str, int]) -> int:
    """Mixed-radix code of features ``names`` (binary unless ``sizes`` says otherwise)."""
    code = 0
    for n in names:
        code = code * sizes.get(n, 2) + f[n]
    return code


def heading_danger(r: Readings, theta_ds: float) -> bool:
    """Eq. 23: the robot's and the nearest mover's directions of motion differ by at
    least ``theta_ds`` (radians); False with no mover in range."""
    return r.theta_d is not None and abs(r.theta_d) >= theta_ds


class StateSpace:
    """Discretization and sub-task selection configured by the ``subtasks`` group.

    Args:
        cfg: The sub-task config (thresholds, theta mode, rule set).
    """

    def __init__(self, cfg: SubtasksCfg):
        self.cfg = cfg
        self.d_m = float(cfg.d_m)
        self.d_near_static, self.d_near_dynamic = cfg.near_static, cfg.near_dynamic
        self.target_near = float(cfg.target_near)
        self.theta_zero = math.radians(cfg.theta_zero_deg)
        self.theta_ds = math.radians(cfg.theta_ds_deg)
        self.danger_mode = cfg.danger  # a checked choice (SubtasksCfg): trusted here
        self.course_clearance = float(cfg.course_clearance)
        self.n_theta = 3 if cfg.theta == "signed" else 2
        self.static_levels = int(cfg.static_levels)
        self.by_min = cfg.sectors == "min"  # Eq. 21 literally: the least of the three
        self.d_very_near_static = cfg.very_near_static
        #: Feature -> number of values, where not binary (:func:`encode`).
        self.sizes = {"theta": self.n_theta}
        if self.static_levels == 3:
            self.sizes.update(dict.fromkeys(STATIC_SECTORS, 3))
        self.rule = SUBTASK_RULES.get(cfg.rules).obj
        #: Feature values -> (sub-task, every space's state, the features).
        self._known: dict[tuple[int, ...], tuple[int, Mapping[str, int], Mapping[str, int]]] = {}
        #: The same, by the compiled code and the target's feature (:meth:`perceive_coded`).
        self._coded: dict[float, tuple[int, Mapping[str, int], Mapping[str, int]]] = {}

    def __getstate__(self) -> dict:
        # the caches hold read-only views, which neither pickle nor copy: they fill again
        return {**self.__dict__, "_known": {}, "_coded": {}}

    def size(self, space: str) -> int:
        """Number of states of ``space`` (a sub-task name or ``all``)."""
        n = 1
        for name in STATE_FEATURES[space]:
            n *= self.sizes.get(name, 2)
        return n

    def features(self, r: Readings) -> dict[str, int]:
        """Discrete features of readings ``r`` (1 = N / near / danger). Static sectors
        are N within ``d_near_static``, moving ones within ``d_near_dynamic`` (both
        default d_m); with ``static_levels: 3`` a static sector within
        ``d_very_near_static`` reads 2 (VN)."""
        return dict(zip(FEATURES, self._values(r), strict=True))

    def _values(self, r: Readings) -> tuple[int, ...]:
        """:meth:`features`' values, in :data:`FEATURES` order."""
        dm, ds = self.d_near_dynamic, self.d_near_static
        th = r.theta
        if self.n_theta == 3:  # 0 zero, 1 left (counter-clockwise), 2 right
            theta = 0 if abs(th) <= self.theta_zero else (1 if th > 0 else 2)
        else:  # the paper's {zero, not zero}
            theta = 0 if abs(th) <= self.theta_zero else 1
        s_l, s_f, s_r = r.static
        if self.static_levels == 3:  # 0 F, 1 N, 2 VN
            vn = self.d_very_near_static
            s_l = (s_l <= ds) + (s_l <= vn)
            s_f = (s_f <= ds) + (s_f <= vn)
            s_r = (s_r <= ds) + (s_r <= vn)
        else:
            s_l, s_f, s_r = int(s_l <= ds), int(s_f <= ds), int(s_r <= ds)
        d_l, d_f, d_r = r.dynamic
        d_l, d_f, d_r = int(d_l <= dm), int(d_f <= dm), int(d_r <= dm)
        if self.by_min:  # graded by min(d_l, d_f, d_r): the nearest sector's grade for all
            s_l = s_f = s_r = max(s_l, s_f, s_r)
            d_l = d_f = d_r = max(d_l, d_f, d_r)
        return (s_l, s_f, s_r, d_l, d_f, d_r,
                int(self.danger(r)), int(r.d_target <= self.target_near), theta)

    def danger(self, r: Readings) -> bool:
        """The theta_d feature: with ``danger: heading`` (Eq. 23) the directions of
        motion differ by at least theta_ds; with ``course`` the nearest mover would come
        within ``course_clearance`` over the horizon if both kept going."""
        if self.danger_mode == "course":
            return (r.theta_d is not None and r.cpa is not None
                    and r.cpa < self.course_clearance)
        return heading_danger(r, self.theta_ds)

    def state(self, f: dict[str, int], space: str) -> int:
        """The integer state of ``space`` (a sub-task name or ``all``) for features ``f``."""
        return encode(f, STATE_FEATURES[space], self.sizes)

    def perceive(self, r: Readings) -> Perception:
        """Features, every space's state and the rule set's sub-task for readings ``r``."""
        key = self._values(r)
        known = self._known.get(key)
        if known is None:  # states and sub-task depend on the features alone
            known = self._known[key] = self._know(key)
        return Perception(r, known[2], known[0], known[1])

    def perceive_coded(self, r: Readings, code: float) -> Perception:
        """:meth:`perceive`, given the features of ``r`` but the target's distance graded
        in compiled code (:func:`hcnm_lab.sensing.kernels.discretize` with
        :meth:`levels`; -1: not graded there)."""
        if code < 0:
            return self.perceive(r)
        key = code * 2.0 + (r.d_target <= self.target_near)  # a float: exact to 2^53
        known = self._coded.get(key)
        if known is None:
            known = self._coded[key] = self._know(self._values(r))
        return Perception(r, known[2], known[0], known[1])

    def levels(self) -> np.ndarray:
        """The thresholds :func:`hcnm_lab.sensing.kernels.discretize` grades a reading
        by (laid out as its ``NEAR_STATIC`` to ``N_STATIC`` say); empty with ``danger:
        course``, which needs the closest approach the kernel does not compute."""
        if self.danger_mode == "course":
            return np.zeros(0)
        return np.array([self.d_near_static, self.d_very_near_static, self.d_near_dynamic,
                         self.theta_zero, self.theta_ds, self.n_theta, self.static_levels],
                        dtype=float)

    def _know(self, key: tuple[int, ...]) -> tuple[int, Mapping[str, int], Mapping[str, int]]:
        """Sub-task, every space's state and the features of feature values ``key``, the
        two mappings read-only: shared by every perception of these features."""
        f = dict(zip(FEATURES, key, strict=True))
        states = {sp: self.state(f, sp) for sp in STATE_FEATURES}
        return self.rule(f), MappingProxyType(states), MappingProxyType(f)

    def describe(self, space: str, state: int) -> str:
        """Human-readable state, e.g. ``s_l=N s_f=F ... theta=left`` (``VN``: very
        near, with ``static_levels: 3``)."""
        names = STATE_FEATURES[space]
        vals = []
        for n in reversed(names):
            k = self.sizes.get(n, 2)
            vals.append(state % k)
            state //= k
        vals.reverse()
        words = []
        for n, v in zip(names, vals, strict=True):
            if n == "theta":
                w = (("zero", "left", "right") if self.n_theta == 3 else ("zero", "nonzero"))[v]
            elif n == "theta_d":
                w = ("safe", "danger")[v]
            else:
                w = SECTOR_WORDS[v]
            words.append(f"{n}={w}")
        return " ".join(words)
