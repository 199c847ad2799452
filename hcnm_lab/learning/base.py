"""What every learner shares: the decision walk down the hierarchy, the reinforcement
signal, per-round statistics and JSON state.

A learner picks one child at each node from Level 1 down to a leaf (a behaviour path,
Def. 1); the leaf acts on the robot; afterwards :meth:`Learner.learn` receives how it
went. Subclasses say how to choose (:meth:`Learner.choose`), how to learn
(:meth:`Learner.update`) and what their policy's probabilities are (:meth:`Learner.policy`).
"""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hcnm_lab.core.errors import UserError, shown
from hcnm_lab.core.files import load_json, write_whole
from hcnm_lab.engine.sim import Outcome
from hcnm_lab.learning.behaviours import Behaviour
from hcnm_lab.learning.hierarchy import Hierarchy
from hcnm_lab.learning.operant import entropies, greedy_tried
from hcnm_lab.learning.orientation import Orientation
from hcnm_lab.sensing.states import Perception, StateSpace


@dataclass(slots=True)
class Decision:
    """One behaviour path chosen at one decision.

    Attributes:
        branch: Sub-task branch index.
        state: The branch's discrete state.
        steps: (node, conditioning state, child index) from Level 1 down.
        leaf: The behaviour that acts.
        e0: The branch's error when chosen; phi0 its orientation (Eq. 5, de/dt = 0).
        path: The path's behaviour names joined by ``/``.
    """

    branch: int
    state: int
    steps: list[tuple[int, int, int]]
    leaf: Behaviour
    e0: float
    phi0: float
    path: str


class Learner:
    """Base class; see the module docstring.

    Args:
        params: The learner's validated parameter dataclass.
        hierarchy: Nodes and branches.
        space: Discretization (for state descriptions).
        orientation: Eq. 5 and the error, shared by all learners for a fair comparison.
        rng: The learner's own generator.
    """

    #: The exploration schedule's name in records: ``temperature`` or ``epsilon``.
    schedule = "temperature"

    def __init__(self, params: Any, hierarchy: Hierarchy, space: StateSpace,
                 orientation: Orientation, rng: np.random.Generator):
        self.params = params
        self.h = hierarchy
        self.space = space
        self.orient = orientation
        self.rng = rng
        self.greedy = False
        self.decisions = 0
        self._visits: Counter[tuple[int, int]] = Counter()
        self._visits_run: Counter[tuple[int, int]] = Counter()
        self._touched: set[tuple[int, int]] = set()
        #: How evaluation rounds choose (``eval_policy``): ``final`` acts as the learner
        #: did at the end of learning (its selection rule at the final temperature or
        #: epsilon, reheating included) without learning; ``learned`` takes the best
        #: tried option by what was learned (P, Q); ``selection`` the selection rule at
        #: zero temperature. A learner without the key (a controller that does not
        #: learn) keeps its own rule.
        self.eval_policy = getattr(params, "eval_policy", "selection")
        #: Collisions in a row so far this round (learners may lift their exploration
        #: floor with it: ``collision_reheat``).
        self.streak = 0
        #: Which children have been tried, per node (the evaluation's ``learned`` rule).
        self.tried = self.node_tables(0.0)
        self._rate_key: tuple[int, int] | None = None
        self._rate = 0.0

    def node_tables(self, value: float) -> list[np.ndarray]:
        """One (conditioning states x children) array per node, filled with ``value``."""
        return [np.full((n.n_cond, len(n.names)), float(value)) for n in self.h.nodes]

    def exploration(self, counter: int) -> float:
        """The exploration rate now (temperature or epsilon): 0 when this round does not
        explore, else :meth:`exploration_rate`, computed once per (``counter``, collision
        streak): it changes once per decision at most."""
        if not self.explores():
            return 0.0
        key = (counter, self.streak)
        if key != self._rate_key:
            self._rate_key = key
            self._rate = self.exploration_rate()
        return self._rate

    def exploration_rate(self) -> float:
        """The exploration rate of the schedule now, with its collision lift (for
        :meth:`exploration`; learners that use it say how)."""
        raise NotImplementedError

    @property
    def name(self) -> str:
        """The learner's registry name (its parameters' ``name``)."""
        return self.params.name

    # -- acting ----------------------------------------------------------------------
    def branch_of(self, obs: Perception) -> int:
        """The branch (sub-task) that decides for ``obs``."""
        return 0 if self.h.structure == "single" else obs.subtask

    def act(self, obs: Perception) -> Decision:
        """Walk from the branch's Level-1 node to a leaf."""
        b = self.branch_of(obs)
        br = self.h.branches[b]
        state = obs.states[br.space]
        node = self.h.nodes[br.root]
        steps = []
        names = []
        learned = self.greedy and self.eval_policy == "learned"
        while True:
            cond = state if node.conditioned else 0
            if learned:
                k = greedy_tried(self.learned(node.id, cond), self.tried[node.id][cond])
            else:
                k = self.choose(node.id, cond)
            steps.append((node.id, cond, k))
            names.append(node.names[k])
            self._touched.add((node.id, cond))
            nxt = node.child_nodes[k]
            if nxt is None:
                leaf = node.leaves[k]
                break
            node = self.h.nodes[nxt]
        self._visits[(b, state)] += 1
        self._visits_run[(b, state)] += 1
        if not self.greedy:
            self.decisions += 1
        e0 = self.orient.error(br.error_kind, obs.readings)
        path = "/".join(names)
        return Decision(b, state, steps, leaf, e0, self.orient.phi(e0), path)

    def reinforcement(self, dec: Decision, outcome: Outcome, obs_after: Perception,
                      duration_s: float) -> float:
        """delta = phi(t) - phi(t+1) of decision ``dec`` (:meth:`Orientation.reinforcement`)."""
        kind = self.h.branches[dec.branch].error_kind
        return self.orient.reinforcement(kind, dec.phi0, dec.e0, outcome, obs_after.readings,
                                         duration_s)

    def learn(self, dec: Decision, outcome: Outcome, obs_after: Perception,
              duration_s: float, ticks: int) -> float:
        """Learn from one executed decision; returns the reinforcement delta."""
        delta = self.reinforcement(dec, outcome, obs_after, duration_s)
        if not self.greedy:
            self.update(dec, delta, outcome, obs_after, ticks)
        if not self.greedy or self.eval_policy == "final":
            self.streak = self.streak + 1 if outcome.collided else 0
        return delta

    # -- for subclasses ----------------------------------------------------------------
    def choose(self, node: int, cond: int) -> int:
        """Child index chosen at ``node`` in conditioning state ``cond``."""
        raise NotImplementedError

    def update(self, dec: Decision, delta: float, outcome: Outcome, obs_after: Perception,
               ticks: int) -> None:
        """Learn from ``dec``."""
        raise NotImplementedError

    def policy(self, node: int, cond: int) -> np.ndarray:
        """The probability of each child at ``node`` in state ``cond`` (for Eq. 4)."""
        raise NotImplementedError

    def learned(self, node: int, cond: int) -> np.ndarray:
        """What the learner has learned of each child at ``node`` in state ``cond``;
        the evaluation rounds (``eval_policy: learned``) take the largest among the
        children tried (``self.tried``)."""
        raise NotImplementedError

    def schedule_value(self) -> float:
        """Current temperature K_B T or epsilon."""
        raise NotImplementedError

    def arrays(self) -> dict[str, list[np.ndarray]]:
        """Named per-node arrays that make up the learned state."""
        raise NotImplementedError

    def scalars(self) -> dict[str, float]:
        """Scalars of the learned state besides the arrays."""
        return {"decisions": self.decisions}

    def warm_start(self, scalars: dict[str, float]) -> None:
        """Adjust scalars after loading a saved state (default: keep them)."""
        self.decisions = int(scalars.get("decisions", 0))

    def reheated(self, floor: float) -> float:
        """An exploration floor lifted by the collisions in a row so far (c, counted up
        to 200): ``floor * collision_reheat^c``, at most ``reheat_max`` (an addition to
        the paper, for learners whose params have both keys: HCNM's temperature, HRLM's
        epsilon)."""
        p = self.params
        return min(floor * p.collision_reheat ** min(self.streak, 200), p.reheat_max)

    # -- rounds and records -----------------------------------------------------------
    def explores(self) -> bool:
        """Whether choices now follow the exploring schedule: always while learning,
        and in evaluation rounds under ``eval_policy: final``."""
        return not self.greedy or self.eval_policy == "final"

    def begin_round(self, greedy: bool = False) -> None:
        """Start an evaluation round (``greedy``: no learning; how it chooses is
        ``eval_policy``) or a learning round."""
        self.greedy = greedy
        self.streak = 0
        self._visits.clear()
        self._touched.clear()

    def round_stats(self) -> dict[str, float]:
        """``learner/*`` records of the round just played."""
        pols = [self.policy(n, c) for n, c in self._touched]
        return {
            f"learner/{self.schedule}": self.schedule_value(),
            "learner/mean_max_p": (float(np.mean([max(p.tolist()) for p in pols])) if pols
                                   else np.nan),  # max of Python floats: = p.max()
            "learner/mean_entropy": float(np.mean(entropies(pols))) if pols else np.nan,
            "learner/states_visited": float(len(self._visits)),
        }

    def most_visited(self, whole_run: bool = True) -> dict[int, int]:
        """For each branch visited so far, its most visited state: over the run up to
        now (default; the state then rarely changes from round to round, so Figs. 6 and
        9 follow one state) or over this round only."""
        best: dict[int, tuple[int, int]] = {}
        visits = self._visits_run if whole_run else self._visits
        for (b, s), n in sorted(visits.items()):
            if b not in best or n > best[b][1]:
                best[b] = (s, n)
        return {b: s for b, (s, _) in best.items()}

    def path_probabilities(self, branch: int, state: int) -> dict[str, float]:
        """Eq. 4: q(path) = product of P along it, for every path of ``branch``."""
        out = {}
        for name, steps in self.h.paths(branch):
            q = 1.0
            for node, k in steps:
                cond = state if self.h.nodes[node].conditioned else 0
                q *= float(self.policy(node, cond)[k])
            out[name] = q
        return out

    # -- persistence -----------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        """The learned state as JSON-ready data."""
        return {
            "learner": self.name,
            "structure": self.h.structure,
            "signature": self.h.signature(),
            "scalars": self.scalars(),
            "arrays": {k: [a.tolist() for a in v] for k, v in self.arrays().items()},
        }

    def load_state_dict(self, data: Any, source: str = "state") -> None:
        """Restore a :meth:`state_dict`, checked whole before anything is changed.

        Raises:
            UserError: The data is not a state of this learner and hierarchy, or its
                arrays do not have this learner's shapes (one line saying what it
                should hold).
        """
        def bad(problem: str) -> UserError:
            return UserError(
                f"learner.init_from: {source} {problem}; it must hold a learner state "
                f"as a run saves it (learner_state.json: an object with 'learner', "
                f"'signature', 'scalars' and 'arrays', from learner={self.name})")

        self._check_state_owner(data, source, bad)
        mine, saved = self.arrays(), data.get("arrays")
        scalars = data.get("scalars", {})
        if not isinstance(saved, dict) or set(saved) != set(mine):
            raise bad(f"has arrays {shown(sorted(saved) if isinstance(saved, dict) else saved)}"
                      f", not {sorted(mine)}")
        if not isinstance(scalars, dict):
            raise bad("has 'scalars' that are not an object")
        loaded = _checked_arrays(mine, saved, bad)
        for (key, i), arr in loaded.items():
            mine[key][i][...] = arr
        self.warm_start(scalars)

    def _check_state_owner(self, data: Any, source: str,
                           bad: Callable[[str], UserError]) -> None:
        """Raise unless ``data`` is an object saved by this learner for this hierarchy."""
        if not isinstance(data, dict):
            kind = {list: "an array", str: "a string", type(None): "null"}.get(
                type(data), "a number")
            raise bad(f"holds {kind}, not an object")
        if data.get("learner") != self.name or data.get("signature") != self.h.signature():
            raise UserError(
                f"learner.init_from: {source} holds a {shown(data.get('learner'))} state for "
                f"another hierarchy; it must come from learner={self.name} with the same "
                "behaviours and subtasks"
            )

    def save(self, path: str | Path) -> Path:
        """Write :meth:`state_dict` as JSON, whole or not at all: through a temporary
        file beside ``path``, so a full disk leaves an earlier state there as it was.

        Raises:
            UserError: The file cannot be written (one line naming it).
        """
        path = Path(path)
        text = json.dumps(self.state_dict())
        try:
            write_whole(path, lambda tmp: tmp.write_text(text))
        except OSError as e:
            raise UserError(f"cannot save the learner state to {str(path)!r} "
                            f"({e.strerror or e})") from None
        return path

    def load(self, path: str | Path) -> None:
        """Read a JSON state written by :meth:`save`.

        Raises:
            UserError: The file is refused (missing, unreadable, past a bound, not JSON:
                :func:`hcnm_lab.core.files.load_json`) or not a state of this learner (one
                line).
        """
        path = Path(path)
        data = load_json(path, "learner.init_from", "learner state")
        self.load_state_dict(data, repr(str(path)))


def _checked_arrays(mine: dict[str, list[np.ndarray]], saved: dict[str, Any],
                    bad: Callable[[str], UserError]) -> dict[tuple[str, int], np.ndarray]:
    """The ``saved`` arrays as float arrays, (key, node) -> array, each checked against
    the learner's own (``mine``: as many, of the same shapes); nothing is changed."""
    loaded = {}
    for key, dsts in mine.items():
        srcs = saved[key]
        if not isinstance(srcs, list) or len(srcs) != len(dsts):
            n = len(srcs) if isinstance(srcs, list) else type(srcs).__name__
            raise bad(f"has {n} {shown(key)} arrays, not {len(dsts)} (one per node)")
        for i, (dst, src) in enumerate(zip(dsts, srcs, strict=True)):
            try:
                arr = np.asarray(src, dtype=float)
            except (TypeError, ValueError):
                raise bad(f"has a {key}[{i}] that is not an array of numbers") from None
            if arr.shape != dst.shape:
                raise bad(f"has {key}[{i}] of shape {arr.shape}, not {dst.shape}")
            loaded[key, i] = arr
    return loaded
