"""The comparison: runs in MLflow -> summary table, the paper's claims with verdicts, figures.

``python -m hcnm_lab.report --experiment paper --out report/`` (see
:mod:`hcnm_lab.report.__main__`) calls :func:`write_report`; the notebook
``notebooks/compare_learners.ipynb`` calls the same functions one at a time.

What is counted (docs/model.md §6): a run is one seed; it *succeeds* when it converges
(reaches the goal with zero collisions) within ``max_rounds``. Every interval is over
seeds, never over rounds: Wilson for a success rate, Newcombe's hybrid score interval for
a difference of success rates, a seeded percentile bootstrap for means and medians, and
for "which learner converges sooner" the probability that a random seed of one beats a
random seed of the other, with never-converged runs ranked last (+inf).

The pieces: :mod:`~hcnm_lab.report.tables` (the summary and the comparisons),
:mod:`~hcnm_lab.report.claims` (the paper's claims as data, one evaluator),
:mod:`~hcnm_lab.report.markdown` (``report.md``), :mod:`~hcnm_lab.report.plots` (the
figures), :mod:`~hcnm_lab.report.format` (how numbers are written). This module reads
the runs and writes the report; the names the notebook uses are importable from here.
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

import pandas as pd

from hcnm_lab.core.errors import UserError
from hcnm_lab.report.aggregate import aggregates_markdown, power_markdown
from hcnm_lab.report.analysis import Analysis, analyse
from hcnm_lab.report.claims import CLAIMS, Claim, ClaimResult, claims, claims_frame, evaluate
from hcnm_lab.report.markdown import (
    claims_markdown,
    comparisons_markdown,
    field_markdown,
    heldout_markdown,
    report_markdown,
    summary_markdown,
    transfer_markdown,
)
from hcnm_lab.report.plots import (
    fig_converged_rounds,
    fig_convergence_time,
    fig_profiles,
    fig_success_rate,
    run_figures,
    write_figures,
)
from hcnm_lab.report.runs import ReportError, consistent, load_runs
from hcnm_lab.report.sections import SectionContext, run_sections, sections_markdown
from hcnm_lab.report.tables import (
    compare,
    comparisons,
    converged_rounds,
    convergence_times,
    label,
    learners_of,
    representative,
    scenes_of,
    study,
    summarize,
    transfer_comparison,
)

#: Importable from here, as the notebook and older code use them.
__all__ = [
    "CLAIMS", "Analysis", "Claim", "ClaimResult", "aggregates_markdown", "analyse",
    "claims", "claims_frame", "field_markdown", "fig_profiles", "power_markdown",
    "claims_markdown", "compare", "comparisons", "comparisons_markdown",
    "convergence_times", "converged_rounds", "evaluate", "fig_converged_rounds",
    "fig_convergence_time", "fig_success_rate", "heldout_markdown", "label",
    "learners_of", "load", "report_markdown", "representative", "run_figures",
    "scenes_of", "study", "summarize", "summary_markdown", "transfer_comparison",
    "transfer_markdown", "write_figures", "write_report",
]


def load(experiments: Sequence[str] | str, uri: str | None = None,
         sweep: str | None = None) -> pd.DataFrame:
    """:func:`hcnm_lab.report.runs.load_runs` for one or more experiments, concatenated."""
    names = [experiments] if isinstance(experiments, str) else list(experiments)
    frames = [load_runs(n, uri, sweep, latest_only=False) for n in names]
    runs = pd.concat(frames, ignore_index=True) if len(frames) > 1 else frames[0]
    attrs = dict(frames[0].attrs)
    attrs["experiments"] = names
    for k in ("n_found", "n_not_finished"):
        attrs[k] = sum(f.attrs.get(k, 0) for f in frames)
    attrs["sweeps"] = sorted({s for f in frames for s in f.attrs.get("sweeps", [])})
    runs.attrs = attrs
    from hcnm_lab.config.seedsets import check_report_seeds

    try:
        check_report_seeds(int(v) for v in runs["seed"].dropna())
    except UserError as e:
        raise ReportError(str(e)) from None
    return consistent(runs)


def write_report(experiments: Sequence[str] | str, out: str | Path, uri: str | None = None,
                 sweep: str | None = None, figures: bool = True,
                 log: Callable[[str], None] | None = None) -> Analysis:
    """Read the runs, analyse them and write ``summary.csv``, ``claims.csv``,
    ``comparisons.csv``, ``across_scenes.csv``, ``improvements.csv``, ``runs.csv``, the
    PNGs and ``report.md`` into ``out``; then
    every registered report section (:mod:`hcnm_lab.report.sections`, plugins loaded
    first) appends its own.

    The report lands whole or not at all: it is written into a folder of its own inside
    ``out`` and its files are moved into ``out`` only once every one is written,
    ``report.md`` last. A failure on the way (a full disk while drawing) leaves ``out``
    as it was, so an earlier report is never mixed with part of a new one.

    Raises:
        ReportError: No such store, experiment or sweep, or no finished runs.
        OSError: A file could not be written (``out`` is left as it was).
    """
    runs = load(experiments, uri, sweep)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    a = analyse(runs)
    part = Path(tempfile.mkdtemp(prefix=".report-partial-", dir=out))
    try:
        a.summary.to_csv(part / "summary.csv", index=False)
        claims_frame(a.claims).to_csv(part / "claims.csv", index=False)
        a.comparisons.to_csv(part / "comparisons.csv", index=False)
        a.across.to_csv(part / "across_scenes.csv", index=False)
        a.improvements.to_csv(part / "improvements.csv", index=False)
        runs.to_csv(part / "runs.csv", index=False)
        if figures:
            write_figures(a, part, runs.attrs.get("uri"), log)
        ctx = SectionContext(runs.attrs.get("uri"), list(runs.attrs.get("experiments", [])),
                             figures)
        extra, failed = run_sections(runs, part, ctx)
        a.problems += failed
        text = report_markdown(a)
        if extra:
            text = text.rstrip("\n") + "\n\n" + sections_markdown(extra, part)
        (part / "report.md").write_text(text)
        _move_in(part, out)
    finally:
        shutil.rmtree(part, ignore_errors=True)
    a.figures = {name: _moved(p, part, out) for name, p in a.figures.items()}
    a.sections = [dataclasses.replace(sec, figures=[_moved(Path(p), part, out)
                                                   for p in sec.figures]) for sec in extra]
    return a


def _move_in(part: Path, out: Path) -> None:
    """Move every file written in ``part`` to the same place in ``out`` (a rename on one
    disk: it needs no room), ``report.md`` last."""
    last = part / "report.md"
    for f in sorted((f for f in part.rglob("*") if f.is_file()), key=lambda f: (f == last, f)):
        dest = out / f.relative_to(part)
        dest.parent.mkdir(parents=True, exist_ok=True)
        os.replace(f, dest)


def _moved(p: Path, part: Path, out: Path) -> Path:
    """Where ``p``, written in ``part``, now is (``p`` itself if it was not in it)."""
    try:
        return out / Path(p).relative_to(part)
    except ValueError:
        return Path(p)
