"""The paper's claims under each reading of what the paper leaves open: the grid, claim by
reading (issue 33; docs/readings.md).

A *reading* is a named set of overrides (``experiment.readings`` in
conf/experiment/readings.yaml; docs/choices.md gives each with the paper's words). The
sweep ``python -m hcnm_lab -m +experiment=readings experiment.reading=<name>`` runs the
claims' cells under it into the MLflow experiment ``readings-<name>``; this module reads
each such experiment back, measures every claim on it with the report's one evaluator
(:func:`hcnm_lab.report.claims.claims`) and lays the results out as a grid.

Two more columns come from the default reading's runs without running anything again,
because the paper also leaves open what *convergence* is measured by (docs/model.md §6):

- ``paper, time = converged round``: the time claims on the converged round's own
  duration (``run/converged_round_time_s``) instead of every round's time summed up to it;
- ``paper, rounds = paths 0.9``: the round claims on the round by which every sub-task's
  leading behaviour path reached probability 0.9 (Figs. 6 and 9), instead of the first
  collision-free round.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from hcnm_lab.report import stats
from hcnm_lab.report.claims import CLAIMS, Claim, claims
from hcnm_lab.report.runs import ReportError, load_runs

#: The MLflow experiment of reading ``name``: ``readings-<name>``
#: (conf/experiment/readings.yaml names it so).
EXPERIMENT_PREFIX = "readings-"
#: The reading every other is set beside: the project's defaults.
DEFAULT = "paper"
#: The claims the grid measures: all but those no run here can measure (the fish's
#: physical robot).
GRID_CLAIMS: list[Claim] = [c for c in CLAIMS if c.measure != "not_measured"]
#: The two readings of the measure, computed on the default reading's runs:
#: column name -> (the claims it changes, the column read, the column it is read as).
MEASURE_READINGS = {
    f"{DEFAULT}, time = converged round": (
        {"time_hcnm_hrlm", "time_reduction", "time_hcnm", "time_hcnm_cnm"},
        "converged_round_time_s", "convergence_time_s"),
    f"{DEFAULT}, rounds = paths 0.9": (
        {"static_rounds", "dynamic_rounds"}, "paths_converged_round", "converged_round"),
}
#: ``<reading>`` + this: the same reading with every learner tuned again under it
#: (conf/experiment/readings.yaml's ``retuned``).
RETUNED_SUFFIX = "_retuned"
#: Verdict -> the grid figure's cell colour.
VERDICT_COLOURS = {stats.HOLDS: "#8fd18f", stats.DOES_NOT_HOLD: "#ef9a8f",
                   stats.CANNOT_TELL: "#dddddd"}


def experiment_of(reading: str) -> str:
    """The MLflow experiment that holds reading ``reading``'s runs."""
    return EXPERIMENT_PREFIX + reading


def as_study(runs: pd.DataFrame) -> pd.DataFrame:
    """A readings sweep's runs as the claims read a study's: each arm's runs have the
    phase tag ``<arm>/<scene>``; the plain comparisons (mixed, utrap) and the transfer
    arm's static phase (HCNM from scratch in the static scene) lose it, the transfer
    arm's dynamic phase keeps it (the transfer claim reads it by that tag)."""
    out = runs.copy()
    plain = ~out["phase"].str.endswith("/dynamic")
    out.loc[plain, "phase"] = ""
    out.attrs = dict(runs.attrs)
    return out


def measured_by(runs: pd.DataFrame, column: str, replaces: str) -> pd.DataFrame:
    """``runs`` with ``column`` read as ``replaces``: the same runs, convergence measured
    another way. Read as the converged round, the behaviour paths' round also decides
    success (the paths reached 0.9 within ``max_rounds``), and runs that did not measure
    the paths (no ``paths_branches``) are left out."""
    out = runs.copy()
    if column == "paths_converged_round":
        out = out[out["paths_branches"].fillna(0) > 0].copy()
        out["success"] = out[column].notna().astype(float)
    out[replaces] = out[column]
    out.attrs = dict(runs.attrs)
    return out


def _rows(reading: str, runs: pd.DataFrame, table: Sequence[Claim]) -> list[dict]:
    return [{"reading": reading, "runs": len(runs), **asdict(r)} for r in claims(runs, table)]


def readings_grid(readings: Sequence[str], uri: str | None = None,
                  table: Sequence[Claim] = GRID_CLAIMS) -> pd.DataFrame:
    """One row per (reading, claim): ``reading``, ``runs`` (finished runs of that
    reading), then :class:`~hcnm_lab.report.claims.ClaimResult`'s fields (``measured``,
    ``est``, ``lo``, ``hi``, ``verdict``, ...). A reading whose experiment holds no
    finished run gives rows that say "not run" (verdict: cannot tell). With the default
    reading among ``readings``, the :data:`MEASURE_READINGS` columns follow it.

    Raises:
        ReportError: None of the readings has a finished run in the store.
    """
    rows: list[dict] = []
    found = 0
    for reading in readings:
        try:
            runs = as_study(load_runs(experiment_of(reading), uri))
        except ReportError:
            rows += [{"reading": reading, "runs": 0, "id": c.id, "claim": c.claim,
                      "paper": c.paper, "scene": c.scene, "measured": "not run",
                      "verdict": stats.CANNOT_TELL, "est": math.nan, "lo": math.nan,
                      "hi": math.nan, "n": 0} for c in table]
            continue
        found += 1
        rows += _rows(reading, runs, table)
        if reading == DEFAULT:
            for name, (ids, column, replaces) in MEASURE_READINGS.items():
                rows += _rows(name, measured_by(runs, column, replaces),
                              [c for c in table if c.id in ids])
    if not found:
        raise ReportError(f"no finished runs of any reading ({', '.join(readings)}) in "
                          f"experiments {experiment_of('<reading>')}; run python -m "
                          "hcnm_lab.study --readings")
    return pd.DataFrame(rows)


def robust(grid: pd.DataFrame) -> pd.DataFrame:
    """Per claim: its verdict under the default reading (``default``), whether every
    reading that measured it gives the same (``robust``), and the readings whose verdict
    differs (``turns_on``)."""
    out = []
    measured = grid[grid["runs"] > 0]
    for cid, g in measured.groupby("id", sort=False):
        base = g[g["reading"] == DEFAULT]["verdict"]
        base_v = base.iloc[0] if len(base) else g["verdict"].iloc[0]
        differ = g[g["verdict"] != base_v]["reading"].tolist()
        out.append({"id": cid, "claim": g["claim"].iloc[0], "default": base_v,
                    "robust": not differ, "turns_on": ", ".join(differ)})
    return pd.DataFrame(out)


def survives_tuning(grid: pd.DataFrame) -> pd.DataFrame:
    """Per claim and reading whose verdict differs from the default's, where the grid
    also holds that reading retuned (``<reading>_retuned``): the three verdicts and
    ``survives``: "yes" when the retuned reading gives the flipped verdict again, "no,
    back to the default's" when it gives the default's, "no" otherwise (a third
    verdict, often cannot tell)."""
    measured = grid[grid["runs"] > 0]
    verdict = {(r.id, r.reading): r.verdict for r in measured.itertuples()}
    out = []
    for r in measured.itertuples():
        again = verdict.get((r.id, r.reading + RETUNED_SUFFIX))
        base = verdict.get((r.id, DEFAULT))
        if again is None or base is None or r.verdict == base:
            continue
        said = ("yes" if again == r.verdict else
                "no, back to the default's" if again == base else "no")
        out.append({"id": r.id, "claim": r.claim, "reading": r.reading, "default": base,
                    "reading_verdict": r.verdict, "retuned": again, "survives": said})
    return pd.DataFrame(out, columns=["id", "claim", "reading", "default",
                                      "reading_verdict", "retuned", "survives"])


def grid_markdown(grid: pd.DataFrame) -> str:
    """The grid as Markdown: a row per claim, a column per reading, each cell the
    estimate with its 95% interval and the verdict."""
    readings = list(dict.fromkeys(grid["reading"]))
    head = "| claim | paper | " + " | ".join(f"`{r}`" if "," not in r else r
                                             for r in readings) + " |"
    lines = [head, "| --- | --- | " + " | ".join("---" for _ in readings) + " |"]
    for _, g in grid.groupby("id", sort=False):
        cells = []
        for r in readings:
            hit = g[g["reading"] == r]
            cells.append("" if hit.empty else
                         f"{hit['measured'].iloc[0]} — **{hit['verdict'].iloc[0]}**")
        lines.append(f"| {g['claim'].iloc[0]} | {g['paper'].iloc[0]} | "
                     + " | ".join(cells) + " |")
    runs = grid.drop_duplicates("reading").set_index("reading")["runs"]
    lines.append("")
    lines.append("Runs per reading: " + ", ".join(f"{r} {int(n)}" for r, n in runs.items()
                                                  if "," not in r) + ".")
    return "\n".join(lines)


#: How the grid figure writes the numbers of a claim, by claim id: (scale, format spec);
#: a claim of rounds (``*_rounds``) as ``g``, any other as whole numbers.
CELL_NUMBERS = {"success_hcnm_cnm": (100, "+.0f"), "time_hcnm_hrlm": (1, ".2f"),
                "time_hcnm_cnm": (1, ".2f"), "time_reduction": (1, ".0%")}
#: The unit after a cell's estimate, by claim id (points, seconds).
CELL_UNITS = {"success_hcnm_cnm": " pts", "time_hcnm": " s"}


def _short(row: pd.Series) -> str:
    """A cell's number for the figure: the estimate and its interval, as the claim
    counts (rounds, a share, points, seconds)."""
    est, lo, hi = row["est"], row["lo"], row["hi"]
    if row.get("runs", 0) == 0:
        return "not run"
    if est is None or (isinstance(est, float) and math.isnan(est)):
        return "-"
    return _estimate_text(row["id"], est, lo, hi)


def _estimate_text(cid: str, est: float, lo: float, hi: float) -> str:
    """Claim ``cid``'s estimate with its unit, over its interval (or what stands in for
    one: a censored estimate of rounds, no interval)."""
    unit = CELL_UNITS.get(cid, "")
    if cid.endswith("_rounds") and math.isinf(est) and not math.isinf(lo):
        return f"beyond {lo - 1:g}\n(never converged)"  # censored at max_rounds
    if math.isnan(lo) or math.isnan(hi):
        return f"{_cell_number(cid, est)}{unit}\n(no interval)"
    return f"{_cell_number(cid, est)}{unit}\n[{_cell_number(cid, lo)}, {_cell_number(cid, hi)}]"


def _cell_number(cid: str, v: float) -> str:
    """One number of claim ``cid``'s cell, written as the claim counts it
    (:data:`CELL_NUMBERS`); ``-`` if there is none, ``never`` if infinite."""
    if math.isnan(v):
        return "-"
    if math.isinf(v):
        return "never"
    if cid.endswith("_rounds"):
        return f"{v:g}"
    scale, spec = CELL_NUMBERS.get(cid, (1, ".0f"))
    return format(v * scale, spec)


def fig_grid(grid: pd.DataFrame) -> Figure:
    """The grid as a figure: claims down, readings across, each cell coloured by its
    verdict and labelled with the estimate and its 95% interval."""
    readings = list(dict.fromkeys(grid["reading"]))
    ids = list(dict.fromkeys(grid["id"]))
    height = 0.78 * len(ids) + 1.2
    fig = Figure(figsize=(1.55 * len(readings) + 3.6, height))
    top = 1 - 0.95 / height  # room for the title, the legend and the readings' names
    ax = fig.add_axes((0.2, 0.02, 0.79, top - 0.02))
    ax.set_xlim(0, len(readings))
    ax.set_ylim(len(ids), 0)
    claim_of = dict(zip(grid["id"], grid["claim"], strict=False))
    for i, cid in enumerate(ids):
        for j, r in enumerate(readings):
            hit = grid[(grid["id"] == cid) & (grid["reading"] == r)]
            if hit.empty:
                ax.add_patch(_cell(j, i, "white"))
                continue
            row = hit.iloc[0]
            ax.add_patch(_cell(j, i, VERDICT_COLOURS.get(row["verdict"], "white")))
            ax.text(j + 0.5, i + 0.5, _short(row), ha="center", va="center", fontsize=7)
    ax.set_xticks(np.arange(len(readings)) + 0.5)
    ax.set_xticklabels([r.replace(", ", ",\n") for r in readings], fontsize=7, rotation=0)
    ax.xaxis.tick_top()
    ax.set_yticks(np.arange(len(ids)) + 0.5)
    ax.set_yticklabels([_wrap(claim_of[c]) for c in ids], fontsize=7)
    ax.tick_params(length=0)
    for s in ax.spines.values():
        s.set_visible(False)
    handles = [_cell(0, 0, c) for c in VERDICT_COLOURS.values()]
    fig.legend(handles, list(VERDICT_COLOURS), loc="upper left", ncol=3, fontsize=7,
               frameon=False, bbox_to_anchor=(0.01, 0.995))
    fig.suptitle("The paper's claims under each reading (95% intervals over seeds)",
                 x=0.6, y=0.995, fontsize=9)
    return fig


def _cell(x: float, y: float, colour: str):
    from matplotlib.patches import Rectangle

    return Rectangle((x + 0.03, y + 0.05), 0.94, 0.9, facecolor=colour, edgecolor="none")


def _wrap(text: str, width: int = 34) -> str:
    import textwrap

    return "\n".join(textwrap.wrap(text, width))


def write_readings(readings: Sequence[str], out: str | Path, uri: str | None = None,
                   figure: bool = True) -> pd.DataFrame:
    """Write ``readings.csv``, ``readings.md`` and ``readings.png`` (the grid) into
    ``out``; returns the grid."""
    grid = readings_grid(readings, uri)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    grid.to_csv(out / "readings.csv", index=False)
    rb = robust(grid)
    text = ["# The paper's claims under each reading", "",
            "Each cell: the estimate, its 95% interval over seeds and the verdict the "
            "interval supports (docs/readings.md says what each reading changes).", "",
            grid_markdown(grid), "", "## Which verdicts turn on a reading", "",
            "| claim | verdict by default | the same under every reading | readings that "
            "change it |", "| --- | --- | --- | --- |"]
    text += [f"| {r.claim} | {r.default} | {'yes' if r.robust else 'no'} | "
             f"{r.turns_on or '-'} |" for r in rb.itertuples()]
    flips = survives_tuning(grid)
    if len(flips):
        text += ["", "## Does a flip survive tuning?", "",
                 f"Where a reading changes a verdict and the grid also holds it with every "
                 f"learner tuned again under it (`<reading>{RETUNED_SUFFIX}`: the same "
                 "tuner, one budget per learner):", "",
                 "| claim | reading | by default | under the reading | every learner "
                 "retuned under it | the flip survives |", "| --- | --- | --- | --- | --- "
                 "| --- |"]
        text += [f"| {f.claim} | `{f.reading}` | {f.default} | {f.reading_verdict} | "
                 f"{f.retuned} | {f.survives} |" for f in flips.itertuples()]
    (out / "readings.md").write_text("\n".join(text) + "\n")
    if figure:
        fig_grid(grid).savefig(out / "readings.png", dpi=130)
    return grid
