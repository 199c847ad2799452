"""The report as Markdown: the summary, claims, comparisons, transfer and held-out tables,
and the whole ``report.md``."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

from hcnm_lab.core.metrics import OUTCOMES, PATHS_CONVERGED_P
from hcnm_lab.report import stats
from hcnm_lab.report.aggregate import aggregates_markdown, outcome_split, power_markdown
from hcnm_lab.report.analysis import Analysis
from hcnm_lab.report.claims import TOLERANCE, ClaimResult
from hcnm_lab.report.format import fmt_ci, fmt_pct_ci, fmt_pts, fmt_round
from hcnm_lab.report.stats import Interval
from hcnm_lab.report.tables import (
    HELDOUT_PREFIX,
    LEARNERS,
    SCENES,
    group,
    label,
    max_rounds_of,
    order,
)


def summary_markdown(summary: pd.DataFrame) -> str:
    """The summary as one Markdown table per scene."""
    parts = []
    for scene in order(summary["scene"], SCENES):
        s = summary[summary["scene"] == scene]
        parts.append(f"### {scene}\n")
        parts.append("| learner | runs | success rate [Wilson 95%] | converged round median "
                     "[IQR] | convergence time s, mean [bootstrap 95%] | eval path ratio "
                     "[bootstrap 95%] | eval reached goal | eval collisions, median | "
                     "collisions in round 1 |")
        parts.append("|---|---|---|---|---|---|---|---|---|")
        for _, r in s.iterrows():
            mr, name = _max_rounds(r), _learner_name(r)
            succ = fmt_pct_ci(Interval(r["success_rate"], r["success_lo"], r["success_hi"]))
            parts.append(
                f"| {name} | {r['runs']} | {succ} ({r['successes']}/{r['runs']}) | "
                f"{fmt_round(r['converged_round_median'], mr)} "
                f"[{fmt_round(r['converged_round_q25'], mr)}, "
                f"{fmt_round(r['converged_round_q75'], mr)}] | "
                f"{fmt_ci(r['convergence_time_mean'], r['convergence_time_lo'], r['convergence_time_hi'], 0, r['converged_n'])} | "
                f"{fmt_ci(r['eval_path_ratio_mean'], r['eval_path_ratio_lo'], r['eval_path_ratio_hi'], 2, r['eval_path_ratio_n'])} | "
                f"{'-' if math.isnan(r['eval_success_rate']) else format(r['eval_success_rate'], '.0%')} | "
                f"{'-' if math.isnan(r['eval_collisions_median']) else format(r['eval_collisions_median'], 'g')} | "
                f"{fmt_ci(r['collisions_round1_mean'], r['collisions_round1_lo'], r['collisions_round1_hi'], 1)} |")
        parts.append("")
    return "\n".join(parts)


def convergence_markdown(summary: pd.DataFrame) -> str:
    """Convergence three ways (docs/model.md §6), one table for every scene: the time
    to the converged round summed over rounds (the report's reading), that round's own
    time, and the round the behaviour paths converged by. Empty if no run recorded
    the last two."""
    if "paths_measured_n" not in summary or (summary["paths_measured_n"].sum() == 0
                                             and summary["round_time_n"].sum() == 0):
        return ""
    lines = ["## Convergence, three ways", "",
             "The paper's convergence time can be read three ways (docs/model.md §6). "
             "*Summed*: every round's simulated time up to the end of the first "
             "collision-free round at the goal (this report's reading, used by the "
             "claims). *Own*: that round's own time. *Paths*: the first round by which "
             "the leading behaviour path of every sub-task's most visited state has "
             f"reached an Eq. 4 probability of {PATHS_CONVERGED_P:g} (Figs. 6 and 9); "
             "its median is over the seeds that measured it (runs stored before the record "
             "existed did not), a seed whose paths never converged counting as beyond the "
             "last round. n: the seeds each figure is over.", "",
             "| scene | learner | converged | summed time s, mean [bootstrap 95%] | own "
             "time s, mean [bootstrap 95%] | paths converged by round, median [IQR] | "
             "paths converged |",
             "|---|---|---|---|---|---|---|"]
    for scene in order(summary["scene"], SCENES):
        for _, r in summary[summary["scene"] == scene].iterrows():
            mr, name = _max_rounds(r), _learner_name(r)
            lines.append(
                f"| {scene} | {name} | {r['successes']}/{r['runs']} | "
                f"{fmt_ci(r['convergence_time_mean'], r['convergence_time_lo'], r['convergence_time_hi'], 0, r['converged_n'])} | "
                f"{fmt_ci(r['round_time_mean'], r['round_time_lo'], r['round_time_hi'], 0, r['round_time_n'])} | "
                f"{fmt_round(r['paths_round_median'], mr)} "
                f"[{fmt_round(r['paths_round_q25'], mr)}, {fmt_round(r['paths_round_q75'], mr)}] | "
                f"{r['paths_converged_n']}/{r['paths_measured_n']} |")
    return "\n".join([*lines, ""])


def _max_rounds(r: pd.Series) -> int | None:
    """A summary row's ``max_rounds`` when its runs share one, else None."""
    return r["max_rounds"] if isinstance(r["max_rounds"], int | np.integer) else None


def _learner_name(r: pd.Series) -> str:
    """A summary row's learner as the tables name it, with its phase if it has one."""
    return label(r["learner"]) + (f" ({r['phase']})" if r.get("phase") else "")


def claims_markdown(results: Sequence[ClaimResult]) -> str:
    """The claims side by side with the measurements and verdicts."""
    lines = ["| claim | scene | paper | here (95% interval over seeds) | verdict | basis; notes |",
             "|---|---|---|---|---|---|"]
    for c in results:
        why = "; ".join(x for x in (c.basis, c.note) if x)
        lines.append(f"| {c.claim} | {c.scene} | {c.paper} | {c.measured} | "
                     f"**{c.verdict}** | {why} |")
    return "\n".join(lines)


def comparisons_markdown(comp: pd.DataFrame) -> str:
    """HCNM against each baseline per scene."""
    if comp.empty:
        return "_No two learners share a scene._\n"
    lines = ["| scene | HCNM vs | success difference, points [Newcombe 95%] | more "
             "successful | P(HCNM converges in fewer rounds) [95%] | P(HCNM converges "
             "sooner) [95%] | converges sooner | mean convergence time HCNM - other, s [95%] |",
             "|---|---|---|---|---|---|---|---|"]
    for _, r in comp.iterrows():
        lines.append(
            f"| {r['scene']} | {label(r['versus'])} | {fmt_pts(r['success_diff'])} "
            f"[{fmt_pts(r['success_diff_lo'])}, {fmt_pts(r['success_diff_hi'])}] | "
            f"{r['more_successful']} | "
            f"{fmt_ci(r['p_fewer_rounds'], r['p_fewer_rounds_lo'], r['p_fewer_rounds_hi'], 2)} | "
            f"{fmt_ci(r['p_sooner'], r['p_sooner_lo'], r['p_sooner_hi'], 2)} | "
            f"{r['converges_sooner']} | "
            f"{fmt_ci(r['time_diff'], r['time_diff_lo'], r['time_diff_hi'], 0)} |")
    return "\n".join(lines) + "\n"


def heldout_markdown(summary: pd.DataFrame) -> str:
    """Per learner, the success rate averaged over the paper's scenes beside the average
    over the held-out scenes (and the lowest held-out scene); empty without held-out
    scenes."""
    if "phase" in summary:
        summary = summary[summary["phase"] == ""]
    held = summary[summary["scene"].str.startswith(HELDOUT_PREFIX)]
    paper = summary[summary["scene"].isin(SCENES)]
    if held.empty:
        return ""
    lines = ["## Held-out scenes", "",
             "Scenes that no tuning used (`conf/env/heldout_*.yaml`): success rate averaged "
             "over the paper's scenes and over the held-out ones, each scene weighing the "
             "same.", "",
             "| learner | paper scenes | held-out scenes | difference | lowest held-out |",
             "| --- | --- | --- | --- | --- |"]
    for learner in order(held["learner"], LEARNERS):
        h = held[held["learner"] == learner]
        p = paper[paper["learner"] == learner]
        low = h.loc[h["success_rate"].idxmin()]
        pm = p["success_rate"].mean() if len(p) else math.nan
        hm = h["success_rate"].mean()
        lines.append(f"| {label(learner)} | {pm:.1%} ({len(p)} scenes) | {hm:.1%} "
                     f"({len(h)} scenes) | {(hm - pm) * 100:+.1f} points | "
                     f"{low['scene']} {low['success_rate']:.0%} |")
    return "\n".join(lines) + "\n"


def transfer_markdown(t: pd.DataFrame) -> str:
    """The transfer comparison as a Markdown table with how to read it."""
    if t.empty:
        return ""
    lines = ["## Transfer, controlled (Sec. 4.2.2)", "",
             "The dynamic scene learned after the static one (each arm keeps what it says), "
             "against the dynamic scene learned from scratch (`scratch`) at the same lambda "
             "and schedule, seed by seed. Differences are arm - scratch (negative: the arm "
             "converges sooner), means over paired seeds with bootstrap 95% intervals; a "
             "run that never converged counts max_rounds + 1 rounds and the whole phase's "
             "time. Arms: `both` keeps P and V and restarts the temperature (the paper), "
             "`P` / `V` keep only one, `keep_T` keeps both and the temperature.", "",
             "| arm | runs | converged | median round | mean time to converge (s) | "
             "rounds, arm - scratch | time (s), arm - scratch |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for _, r in t.iterrows():
        def diff(iv: Any, digits: int) -> str:
            if not isinstance(iv, stats.Interval) or not iv.defined:
                return "-"
            return fmt_ci(iv.est, iv.lo, iv.hi, digits)
        mt = r["mean_time_s"]
        lines.append(
            f"| {r['arm']} | {r['runs']} | {fmt_pct_ci(r['converged'])} | "
            f"{'-' if math.isnan(r['median_round']) else f'{r.median_round:g}'} | "
            f"{fmt_ci(mt.est, mt.lo, mt.hi, 0, mt.n) if mt.defined else '-'} | "
            f"{diff(r.get('d_rounds'), 2)} | {diff(r.get('d_time_s'), 0)} |")
    return "\n".join(lines) + "\n"


#: The report's figures: name -> (title, the one line saying what to look for).
FIGURE_CAPTIONS = {
    "convergence_time": ("Convergence time per learner (Figs. 11, 13)",
                         "Lower is sooner; a learner's diamond below another's, with the "
                         "intervals apart, converges sooner in that scene (the count says "
                         "how many seeds converged at all)."),
    "success_rate": ("Success rate per learner and scene",
                     "Taller bars converge more often; where the black intervals overlap, "
                     "the seeds cannot tell the learners apart."),
    "converged_rounds": ("Converged-round distributions",
                         "Mass to the left is learning in fewer rounds; the last bin is "
                         "the seeds that never converged."),
    "profiles": ("Performance profiles of SPL across scenes",
                 "A curve above another at every tau is better overall; where the bands "
                 "overlap, the seeds cannot tell."),
}


def report_markdown(a: Analysis) -> str:
    """``report.md``: provenance, method, claims, summary, comparisons, figures."""
    at = a.runs.attrs
    lines = [*_provenance(a),
             "",
             "## How to read this",
             "",
             "A run is one seed. It *succeeds* when it converges, i.e. some learning round "
             "reaches the goal with zero collisions, within `max_rounds` (docs/model.md §6). Every "
             "interval is a 95% interval over seeds, never over rounds: Wilson for a "
             "success rate; Newcombe's hybrid score interval (built from the two Wilson "
             "intervals) for a difference of success rates; a seeded percentile bootstrap "
             f"({stats.N_RESAMPLES:,} resamples) for means and medians; for \"converges "
             "sooner\" the probability that a random seed of one learner beats a random "
             "seed of the other (ties count half; a run that never converged ranks last), "
             "with a bootstrap interval. Convergence times are means over the seeds that "
             "converged (n given).",
             "",
             "Verdicts follow the intervals. A comparison (\"A better than B\") **holds** "
             "when the whole interval of the improvement is above no-difference, **does "
             "not hold** when none of it is, and otherwise we **cannot tell**. A point "
             "value (\"3 rounds\") holds when the whole interval lies within the paper's "
             f"value +- a band ({TOLERANCE['rounds']:g} round; "
             f"{TOLERANCE['share'] * 100:.0f} points for shares; "
             f"{TOLERANCE['time_rel']:.0%} for times), does not hold when the whole "
             "interval lies outside the band, and otherwise we cannot tell.",
             "",
             "## The paper's claims",
             "",
             claims_markdown(a.claims),
             "",
             "## Per scene and learner",
             "",
             summary_markdown(a.summary),
             convergence_markdown(a.summary),
             "## HCNM against the baselines",
             "",
             comparisons_markdown(a.comparisons),
             transfer_markdown(a.transfer),
             heldout_markdown(a.summary),
             field_markdown(a.summary),
             aggregates_markdown(a.across, a.improvements, outcome_split(a.runs)),
             power_markdown(a.runs),
             "## Figures",
             ""]
    lines += _figures_section(a)
    lines += _representatives_section(a)
    problems = list(at.get("problems", [])) + a.problems
    if problems:
        lines[lines.index("## How to read this"):lines.index("## How to read this")] = [
            "## Provenance warnings", "",
            "Read these first: the runs below do not all come from one configuration.", "",
            *[f"- {p}" for p in problems], ""]
    return "\n".join(lines)


def _provenance(a: Analysis) -> list[str]:
    """The report's title and where its runs come from: store, sweeps, runs used and
    left out, code, seeds and rounds per group (and a warning if they are few)."""
    r = a.runs
    at = r.attrs
    return [f"# HCNM Lab: the comparison ({', '.join(at.get('experiments', [at.get('experiment', '')]))})",
            "",
            f"- Store: `{at.get('uri', '')}`; sweeps: {', '.join(at.get('sweeps') or []) or 'none tagged'}",
            f"- Runs used: {len(r)} finished (one per scene, learner and seed); "
            f"not finished and left out: {at.get('n_not_finished', 0)}; runs of another "
            f"configuration left out: {at.get('n_other_config', 0)}; older duplicates of "
            f"a seed left out: {at.get('n_duplicates', 0)}",
            f"- Code: {_commits(r)}",
            f"- Seeds per group: {', '.join(sorted({str(n) for n in a.summary['runs']}))}; "
            f"max_rounds: {', '.join(sorted({str(v) for v in a.summary['max_rounds']}))}",
            *_few_seeds(a.summary)]


def _figures_section(a: Analysis) -> list[str]:
    """Each of the :data:`FIGURE_CAPTIONS` figures that was drawn, with its caption."""
    lines: list[str] = []
    for name, (cap, look) in FIGURE_CAPTIONS.items():
        if name in a.figures:
            lines += [f"### {cap}", "", f"![{cap}]({a.figures[name].name})", "",
                      f"_{look}_", ""]
    return lines


def _representatives_section(a: Analysis) -> list[str]:
    """The representative seeds, how to read their figures, and each seed's line and
    figures; empty without representatives."""
    if a.representatives is None or not len(a.representatives):
        return []
    lines = ["### Representative seeds", "",
             "Per scene and learner, the seed whose converged round is closest to the "
             "group's median (then its convergence time, then the lowest seed): its "
             "paths over the scene (every round; evaluation in black; collisions as "
             "red crosses, drawn where the robot was put back) and the Eq. 4 "
             "behaviour-path probabilities of each sub-task's most visited state by "
             "round (Figs. 5, 6, 8, 9). The state is the most visited one of the run "
             "up to that round (it is written above each panel), so it seldom "
             "changes; when it does, a jump is a change of state, not of learning. "
             "HRLM has no operant probabilities: its curves are the "
             "epsilon-greedy action probabilities of its Q-table, which jump between 0 "
             "and 1 whenever the greedy action changes.", ""]
    for _, rep in a.representatives.iterrows():
        lines += _representative_lines(a, rep)
    lines.append("")
    return lines


def _representative_lines(a: Analysis, rep: pd.Series) -> list[str]:
    """One representative seed: its scene, learner, seed and converged round, then its
    path and probability figures (those drawn)."""
    key = rep["key"]
    mr = max_rounds_of(group(a.runs, rep["scene"], rep["learner"]))
    cr = fmt_round(math.inf if math.isnan(rep["converged_round"])
                   else rep["converged_round"], mr)
    ph = f" (transfer phase {rep['phase']})" if rep["phase"] else ""
    lines = [f"- {rep['scene']}{ph}, {label(rep['learner'])}: seed {rep['seed']} "
             f"(converged round {cr}), run `{rep['run_id']}`"]
    for kind in ("paths", "probabilities"):
        if f"{kind}_{key}" in a.figures:
            lines.append(f"  ![{kind} {key}]({kind}_{key}.png)")
    return lines


def _commits(runs: pd.DataFrame) -> str:
    pairs = runs.groupby(["git_commit", "git_dirty"]).size()
    if pairs.empty:
        return "not recorded"
    return "; ".join(f"`{c[:10] or '?'}`{' (uncommitted changes)' if d == 'true' else ''}: "
                     f"{n} runs" for (c, d), n in pairs.items())


def _few_seeds(summary: pd.DataFrame) -> list[str]:
    few = summary[summary["runs"] < 10]
    if few.empty:
        return []
    return [f"- **Few seeds**: {len(few)} of {len(summary)} groups have fewer than 10 "
            "seeds; with so few the percentile bootstrap is too narrow and the verdicts "
            "below are weak evidence either way."]


def _pct(v: float) -> str:
    return "-" if math.isnan(v) else f"{v:.0%}"


def _field_row(scene: str, r: pd.Series) -> str:
    """One row of :func:`field_markdown`."""
    split = " / ".join(_pct(r[f"eval_outcome_{o}_rate"]) for o in OUTCOMES)
    near = " / ".join(_num(r[f"eval_near_misses_{d}_mean"], ".0f") for d in ("25cm", "50cm"))
    spl = fmt_ci(r["eval_spl_mean"], r["eval_spl_lo"], r["eval_spl_hi"], 2, r["eval_spl_n"])
    return (f"| {scene} | {_learner_name(r)} | {spl} | {split} (n={r['eval_outcome_n']}) | "
            f"{_pct(r['eval_success_rate'])} | {near} | "
            f"{_num(r['eval_min_clearance_median'], '.2f')} |")


def _num(v: float, spec: str) -> str:
    return "-" if math.isnan(v) else format(v, spec)


def field_markdown(summary: pd.DataFrame) -> str:
    """The field's measures of the evaluation rounds (docs/metrics.md), one table for
    every scene; empty if no run stored them."""
    if "eval_spl_n" not in summary or summary["eval_outcome_n"].sum() == 0:
        return ""
    if "phase" in summary:
        summary = summary[summary["phase"] == ""]
    lines = ["## The field's measures", "",
             "The evaluation round (learning off) measured as navigation papers measure it "
             "(docs/metrics.md). *SPL*: success weighted by path length (Anderson et al. "
             "2018), reaching the goal counts, 1 = on the shortest path; mean over seeds "
             "with a bootstrap 95% interval. *Outcome* as CrowdNav counts it: *success* "
             "reaches the goal without touching anything, *collision* touched something "
             "(reaching the goal afterwards or not), *timeout* neither; beside it this "
             "project's own *reached goal* (collisions counted apart). *Near misses*: "
             "0.1 s ticks with the body within 0.25 m / 0.5 m of an obstacle (robot_sf's "
             "thresholds), mean per round. *Least clearance*: the median over seeds of the "
             "round's least clearance (m).", "",
             "| scene | learner | SPL, mean [bootstrap 95%] | success / collision / timeout "
             "| reached goal | near misses < 0.25 m / < 0.5 m | least clearance, median (m) |",
             "|---|---|---|---|---|---|---|"]
    for scene in order(summary["scene"], SCENES):
        lines += [_field_row(scene, r) for _, r in summary[summary["scene"] == scene].iterrows()
                  if r["eval_outcome_n"] > 0]
    return "\n".join([*lines, ""])
