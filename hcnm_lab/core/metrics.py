"""Metric names: the one place that says what a record is called where.

A round's records are ``round/*`` (the engine's measures) and ``learner/*`` (the
learner's schedule, such as its temperature); a greedy evaluation round's records are
the same measures under ``eval/*``. A run's summary is ``run/*`` (convergence, over the
learning rounds) and ``eval/*`` (the mean of each evaluation record). MLflow keeps each
key's history under one name, so the stored summary puts those means under
``eval_mean/*`` beside the per-round ``eval/*`` history; :func:`stored_summary` and
:func:`summary_from_stored` are the two directions of that mapping, so a run resumed
from the store returns the keys of a fresh run. Behaviour-path probabilities (Eq. 4) are a
table, :data:`PATHS_TABLE`, not metrics: as metrics they were 37% of a paper sweep's metric
rows (44,665 of 121,937), and storing metric rows is the tracking's largest cost. Runs
stored before it hold them as ``paths/<sub-task>/<behaviour path>`` metrics.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

ROUND = "round/"
LEARNER = "learner/"
EVAL = "eval/"
RUN = "run/"
#: Runs stored before :data:`PATHS_TABLE`: a behaviour path's probability, by round.
PATHS = "paths/"
#: The artifact of a run's Eq. 4 behaviour-path probabilities: one row per learning
#: round, sub-task and behaviour path, in the columns :data:`PATHS_COLUMNS`.
PATHS_TABLE = "path_probabilities.parquet"
#: The columns of :data:`PATHS_TABLE`: the round, the sub-task, the behaviour path, its P.
PATHS_COLUMNS = ("step", "subtask", "path", "p")
#: The stored name of the summary's ``eval/*`` means.
EVAL_MEAN = "eval_mean/"
#: ``round/leading_p/<branch>``: after the round, the largest Eq. 4 probability among a
#: branch's behaviour paths in its most visited state (the curves of Figs. 6 and 9).
LEADING_P = ROUND + "leading_p/"
#: The round a run's behaviour paths converged by (docs/model.md §6), and its threshold:
#: a branch's leading path at this probability or more. The paper reads convergence off
#: Figs. 6 and 9 without a number; 0.9 is this project's reading.
PATHS_CONVERGED = RUN + "paths_converged_round"
PATHS_CONVERGED_P = 0.9
#: How many branches a run's rounds recorded a leading probability for: 0 or missing (a
#: run stored before the record existed) means its paths were not measured, where NaN in
#: :data:`PATHS_CONVERGED` means measured and never converged.
PATHS_BRANCHES = RUN + "paths_branches"

# -- the field's measures (docs/metrics.md has each definition and its source) -----------
#: SPL, success weighted by path length (Anderson et al. 2018, "On Evaluation of Embodied
#: Navigation Agents"): S * l / max(p, l) for a round, S its reach-the-goal success, l
#: the shortest collision-free path, p the path driven; so success / max(path_ratio, 1),
#: 0 for a round that did not reach the goal, NaN where l is not known.
SPL = ROUND + "spl"
#: The outcome as CrowdNav and its successors count it, one of three (they sum to 1): a
#: round is a *success* when it reaches the goal with no collision, a *collision* when it
#: touched anything at all (whether or not it reached the goal afterwards), else a
#: *timeout*. This project's own success (``round/success``, reach the goal, collisions
#: counted apart) is the other view of the same round.
OUTCOME = ROUND + "outcome/"
OUTCOMES = ("success", "collision", "timeout")
#: Near-miss thresholds (m of clearance, body to obstacle surface), robot_sf's values.
NEAR_MISS_M = (0.25, 0.5)
#: Simulated seconds to the goal in a round that reached it, NaN otherwise.
TIME_TO_GOAL = ROUND + "time_to_goal_s"


def outcome_key(outcome: str) -> str:
    """``round/outcome/<outcome>``, one of :data:`OUTCOMES`."""
    if outcome not in OUTCOMES:
        raise ValueError(f"unknown outcome {outcome!r}; known: {', '.join(OUTCOMES)}")
    return OUTCOME + outcome


def near_miss_key(d: float) -> str:
    """``round/near_misses_<cm>cm``: the ticks (0.1 s each) not in collision whose
    clearance is below ``d`` m."""
    return f"{ROUND}near_misses_{round(d * 100):d}cm"


def outcome_records(reached: bool, collisions: float) -> dict[str, float]:
    """The three :data:`OUTCOMES` of a round as 0/1 records (exactly one is 1)."""
    got = "collision" if collisions > 0 else "success" if reached else "timeout"
    return {outcome_key(o): float(o == got) for o in OUTCOMES}


def spl(reached: bool, path_ratio: float) -> float:
    """A round's SPL (:data:`SPL`) from its success and its path ratio p / l."""
    if not reached:
        return 0.0
    return 1.0 / max(path_ratio, 1.0) if not math.isnan(path_ratio) else math.nan


#: Report column -> the summary key it reads (``hcnm_lab.report.runs``).
REPORT_COLUMNS = {
    "success": "run/success",
    "converged_round": "run/converged_round",
    "convergence_time_s": "run/convergence_time_s",
    "converged_round_time_s": "run/converged_round_time_s",
    "paths_converged_round": PATHS_CONVERGED,
    "paths_branches": PATHS_BRANCHES,
    "rounds": "run/rounds",
    "collisions_round1": "run/collisions_round1",
    "eval_success": "eval/success",
    "eval_path_ratio": "eval/path_ratio",
    "eval_collisions": "eval/collisions",
    "eval_sim_time_s": "eval/sim_time_s",
    "eval_spl": "eval/spl",
    "eval_outcome_success": "eval/outcome/success",
    "eval_outcome_collision": "eval/outcome/collision",
    "eval_outcome_timeout": "eval/outcome/timeout",
    "eval_near_misses_25cm": "eval/near_misses_25cm",
    "eval_near_misses_50cm": "eval/near_misses_50cm",
    "eval_min_clearance_m": "eval/min_clearance_m",
    "eval_time_to_goal_s": "eval/time_to_goal_s",
    "eval_path_length_m": "eval/path_length_m",
}


def leading_key(branch: str) -> str:
    """The record of ``branch``'s leading behaviour-path probability (:data:`LEADING_P`)."""
    return LEADING_P + branch


def eval_key(key: str) -> str:
    """A round record's name in an evaluation round: ``round/x`` and ``learner/x``
    become ``eval/x``."""
    return EVAL + key.split("/", 1)[1]


def evaluation_records(records: Mapping[str, float]) -> dict[str, float]:
    """A greedy round's records under their ``eval/*`` names."""
    return {eval_key(k): v for k, v in records.items()}


def evaluation_means(evals: list[Mapping[str, float]]) -> dict[str, float]:
    """The summary's ``eval/*`` part: the mean of each record over the evaluation
    rounds (their raw ``round/*`` records); empty without evaluation rounds."""
    keys = evals[0] if evals else []
    return {eval_key(k): float(np.mean([e[k] for e in evals])) for k in keys}


def path_key(subtask: str, path: str) -> str:
    """The metric a run stored before :data:`PATHS_TABLE` kept a behaviour path's Eq. 4
    probability in ``subtask`` under."""
    return f"{PATHS}{subtask}/{path}"


def stored_key(summary_key: str) -> str:
    """The name a summary value is stored under: ``run/*`` as it is, the ``eval/*``
    means as ``eval_mean/*``."""
    if summary_key.startswith(RUN):
        return summary_key
    return EVAL_MEAN + summary_key.split("/", 1)[-1]


def stored_summary(summary: Mapping[str, Any]) -> dict[str, float]:
    """The summary's numbers under their stored names (:func:`stored_key`)."""
    return {stored_key(k): float(v) for k, v in summary.items() if is_number(v)}


def summary_from_stored(metrics: Mapping[str, float]) -> dict[str, float]:
    """A stored run's summary under the keys of a fresh run's (``run/*``, ``eval/*``);
    ``run/success`` is NaN if the run did not store it."""
    out = {k: float(v) for k, v in metrics.items() if k.startswith(RUN)}
    out.update({EVAL + k[len(EVAL_MEAN):]: float(v) for k, v in metrics.items()
                if k.startswith(EVAL_MEAN)})
    out.setdefault("run/success", math.nan)
    return out


def report_keys(column: str) -> tuple[str, ...]:
    """The stored keys a report column is read from, in order of preference: the stored
    summary, then (for ``eval/*``) the per-round history's last value, which runs logged
    before the ``eval_mean/*`` summary carry."""
    key = REPORT_COLUMNS[column]
    stored = stored_key(key)
    return (stored,) if stored == key else (stored, key)


def is_number(v: Any) -> bool:
    """A value a metric can hold (booleans and text are not)."""
    return isinstance(v, int | float | np.floating | np.integer) and not isinstance(v, bool)

