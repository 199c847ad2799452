"""Rounds and runs (docs/model.md §6): the loop that joins engine, sensing and learner.

A round starts the robot at the start pose with the movers at their initial states and
ends on arrival or at the time limit; learning carries over between rounds. A run is up
to ``max_rounds`` learning rounds and ``eval_rounds`` greedy evaluation rounds. Records
go to a writer (console, MLflow, ...) one round at a time; the runner never knows which.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hcnm_lab.core.metrics import (
    LEADING_P,
    NEAR_MISS_M,
    PATHS_BRANCHES,
    PATHS_CONVERGED,
    PATHS_CONVERGED_P,
    SPL,
    TIME_TO_GOAL,
    evaluation_means,
    evaluation_records,
    leading_key,
    near_miss_key,
    outcome_records,
    spl,
)
from hcnm_lab.engine.sim import Engine
from hcnm_lab.learning.base import Learner
from hcnm_lab.sensing.kernels import play_and_read
from hcnm_lab.sensing.sensor import Sensor
from hcnm_lab.sensing.states import SUBTASKS, Perception, StateSpace
from hcnm_lab.tracking.writer import Writer


@dataclass
class RoundResult:
    """Everything a round produced.

    Attributes:
        records: Metric name -> value (docs/model.md §6).
        trajectory: (n, 6) tick, x, y, heading, decision index, collision flag.
        decisions: One (tick started, sub-task name, behaviour path, delta) per decision.
        path_probs: Sub-task -> {behaviour path -> Eq. 4 probability} for its most
            visited state of the run so far.
        states: Sub-task -> description of that most visited state.
    """

    records: dict[str, float]
    trajectory: np.ndarray
    decisions: list[tuple[int, str, str, float]]
    path_probs: dict[str, dict[str, float]] = field(default_factory=dict)
    states: dict[str, str] = field(default_factory=dict)
    evaluation: bool = False


@dataclass
class World:
    """The parts a run plays with: engine, sensor, discretization, learner."""

    engine: Engine
    sensor: Sensor
    space: StateSpace
    learner: Learner
    stand_still_ticks: int
    shortest_path: float = math.nan

    def __post_init__(self):
        # the event engine's kernel reads the sensor where each behaviour ends: one
        # compiled call a decision (bit for bit the reading perceive would make then)
        eng, sensor = self.engine, self.sensor
        if eng.engine == "events" and sensor.scene is eng.scene:
            args = sensor.fused_args(eng.dyn_moving, self.space.levels())
            if args is not None:
                eng.read_after(play_and_read, args)

    def perceive(self) -> Perception:
        """Read the sensor at the robot's pose and the movers' now, and discretize it
        (Defs. 4-5, Eqs. 20-24): what the learner sees before each decision."""
        eng, sensor = self.engine, self.sensor
        s = eng.state
        if eng.was_read():  # read by the engine's kernel where the behaviour ended
            out = sensor.after_out.tolist()
            r = sensor.readings(out, s.x, s.y, s.heading, eng.row(), eng.tracks, eng.dyn_speed)
            return self.space.perceive_coded(r, out[9])
        r = sensor.read_row(s.x, s.y, s.heading, eng.row(), eng.tracks, eng.dyn_moving,
                            eng.dyn_speed)
        return self.space.perceive(r)


def play_round(w: World, greedy: bool = False) -> RoundResult:
    """Play one round; the learner learns unless ``greedy``."""
    eng, space, learner = w.engine, w.space, w.learner
    wall0 = time.perf_counter()
    env = eng.reset()
    learner.begin_round(greedy)
    decisions: list[tuple[int, str, str, float]] = []
    shares = [0, 0, 0]
    dt = eng.dt
    perceive = w.perceive

    def agent():
        obs = perceive()
        while True:
            dec = learner.act(obs)
            shares[obs.subtask] += 1
            start = eng.tick
            out = yield eng.execute(dec.leaf.command(w.stand_still_ticks))
            nxt = perceive()
            delta = learner.learn(dec, out, nxt, out.ticks * dt, out.ticks)
            decisions.append((start, SUBTASKS[obs.subtask], dec.path, delta))
            if out.arrived or out.timed_out or out.ended:
                return
            obs = nxt

    env.run(until=env.process(agent()))
    n = max(len(decisions), 1)
    success = eng.arrived
    ratio = eng.path_length / w.shortest_path if success else math.nan
    clear = eng.clearances(max(NEAR_MISS_M))
    rec = {
        "round/success": float(success),
        "round/collisions": float(eng.collisions),
        "round/collisions_dynamic": float(eng.collisions_dynamic),
        "round/sim_time_s": eng.sim_time,
        "round/path_length_m": eng.path_length,
        "round/path_ratio": ratio,
        "round/decisions": float(len(decisions)),
        "round/min_clearance_m": float(clear.min()) if len(clear) else math.nan,
        "round/converged": float(success and eng.collisions == 0),
        SPL: spl(success, ratio),
        TIME_TO_GOAL: eng.sim_time if success else math.nan,
        **outcome_records(success, eng.collisions),
    }
    for d in NEAR_MISS_M:  # not measured without a recorded trajectory
        rec[near_miss_key(d)] = float((clear < d).sum()) if eng.record else math.nan
    for i, name in enumerate(SUBTASKS):
        rec[f"round/share_{name}"] = shares[i] / n
    rec.update(learner.round_stats())
    probs, states = {}, {}
    for b, s in learner.most_visited().items():
        br = learner.h.branches[b]
        probs[br.name] = learner.path_probabilities(b, s)
        states[br.name] = space.describe(br.space, s)
        rec[leading_key(br.name)] = max(probs[br.name].values(), default=math.nan)
    rec["round/wall_time_s"] = time.perf_counter() - wall0
    return RoundResult(rec, eng.trajectory(), decisions, probs, states, greedy)


def summarize(rounds: list[dict[str, float]],
              evals: list[dict[str, float]]) -> dict[str, Any]:
    """A run's summary from its learning rounds' and evaluation rounds' records (both as
    ``round/*``), in the order they were played (docs/model.md §6).

    ``run/converged_round``: the first learning round (counted from 1) whose
    ``round/converged`` is set (it reached the goal with no collision); NaN if none.
    Its time three ways (docs/model.md §6): ``run/convergence_time_s``, the simulated
    seconds of every round up to and including that one; ``run/converged_round_time_s``,
    that round's own seconds; and ``run/paths_converged_round``, the first round by which
    the leading behaviour path of every branch (sub-task) has reached
    :data:`hcnm_lab.core.metrics.PATHS_CONVERGED_P` at least once (Figs. 6 and 9), with each
    branch's own round under ``run/paths_converged_round/<branch>``; each NaN if never.
    ``run/success``: 1 if the run converged, else 0. ``run/rounds``: learning rounds
    played. ``run/collisions_round1``: round 1's collisions (NaN without rounds).
    ``eval/*``: the mean of each evaluation record
    (:func:`hcnm_lab.core.metrics.evaluation_means`).
    """
    converged, elapsed, conv_time, round_time = math.nan, 0.0, math.nan, math.nan
    for i, rec in enumerate(rounds, 1):
        elapsed += rec["round/sim_time_s"]
        if rec["round/converged"]:
            converged, conv_time, round_time = float(i), elapsed, rec["round/sim_time_s"]
            break
    summary: dict[str, Any] = {
        "run/converged_round": converged,
        "run/convergence_time_s": conv_time,
        "run/converged_round_time_s": round_time,
        "run/success": float(not math.isnan(converged)),
        "run/rounds": float(len(rounds)),
        "run/collisions_round1": rounds[0]["round/collisions"] if rounds else math.nan,
    }
    summary.update(paths_converged(rounds))
    summary.update(evaluation_means(evals))
    return summary


def paths_converged(rounds: list[dict[str, float]],
                    p: float = PATHS_CONVERGED_P) -> dict[str, float]:
    """``run/paths_converged_round/<branch>``: the first round (from 1) whose
    ``round/leading_p/<branch>`` reaches ``p``, NaN if none; ``run/paths_converged_round``:
    the latest of these (the round by which every branch had), NaN if a branch never did
    or the rounds hold no branch; ``run/paths_branches``: how many branches there were
    (0: not measured, as in rounds stored before the record existed)."""
    branches = list(dict.fromkeys(k[len(LEADING_P):] for rec in rounds for k in rec
                                  if k.startswith(LEADING_P)))
    first = {b: _first_round_reaching(rounds, LEADING_P + b, p) for b in branches}
    out = {f"{PATHS_CONVERGED}/{b}": r for b, r in first.items()}
    out[PATHS_CONVERGED] = max(first.values()) if first and not any(
        math.isnan(r) for r in first.values()) else math.nan
    out[PATHS_BRANCHES] = float(len(first))
    return out


def _first_round_reaching(rounds: list[dict[str, float]], key: str, p: float) -> float:
    """The first round (from 1) whose ``key`` is at least ``p``; NaN if none."""
    return next((float(i) for i, rec in enumerate(rounds, 1)
                 if rec.get(key, math.nan) >= p), math.nan)


def run_rounds(w: World, max_rounds: int, eval_rounds: int, writer: Writer | None = None,
               stop_at_convergence: bool = False) -> dict[str, Any]:
    """A run: learning rounds, then greedy evaluation rounds; returns the summary
    (:func:`summarize`) and, under ``rounds``, every learning round's records."""
    step = 0
    rounds: list[dict[str, float]] = []
    for _ in range(1, max_rounds + 1):
        res = play_round(w)
        step += 1
        rounds.append(res.records)
        if writer is not None:
            writer.log_round(step, res.records, res)
        if stop_at_convergence and res.records["round/converged"]:
            break
    evals: list[dict[str, float]] = []
    for _ in range(eval_rounds):
        res = play_round(w, greedy=True)
        step += 1
        evals.append(res.records)
        if writer is not None:
            writer.log_round(step, evaluation_records(res.records), res)
    summary = summarize(rounds, evals)
    if writer is not None:
        writer.log_summary(summary)
    summary["rounds"] = rounds
    return summary
