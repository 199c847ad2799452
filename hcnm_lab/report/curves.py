"""Sample-efficiency curves: every learner given a long budget of learning rounds, and
how often its rounds succeed, round after round.

``python -m hcnm_lab.bench curves --learners hcnm hrlm dqn ppo --scenes mixed
heldout_clutter --seeds 3 --rounds 200 --out DIR`` plays every (scene, learner, seed) for
``--rounds`` learning rounds (no evaluation round, no stop at convergence; other
``key=value`` arguments are overrides for every run) on ``--jobs`` processes, and keeps
each run's rounds as ``DIR/runs/<scene>__<learner>__<seed>__<config digest>.csv``, written
whole when the run ends: the same command again plays only the runs not yet on disk, and a
run whose config changed since (a default, a tuned value, an override) is played anew,
never read from an older file. Then it writes

* ``DIR/curves.png``: per scene, the share of converged rounds (reached the goal, no
  collision), the share that reached the goal (collisions or not) and the SPL of the
  learning rounds against rounds (log scale, in windows that widen with the round, so
  the paper's first ten keep their detail): the mean over seeds, and the range of the
  seeds' own window means shaded;
* ``DIR/curves.md`` (and printed): per scene and learner, the converged share of rounds
  1-10 (the paper's budget) and of the last ``--window`` rounds, the share of those that
  reached the goal and their SPL, the first window whose mean converged share reaches
  one half, and the simulated hours the runs played, so that a budget reads both in
  rounds and in simulated time.

The rounds are learning rounds: they explore (an evaluation round does not); the curve
is what a learner achieves while it learns.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

#: Per-round records each run's CSV keeps (``round/<name>``).
COLUMNS = ("success", "converged", "spl", "collisions", "sim_time_s", "decisions")
#: The paper's budget of learning rounds (docs/model.md §6).
PAPER_ROUNDS = 10
#: The figure's rows: a round's record and its axis label.
MEASURES = (("converged", "converged share"), ("success", "reached the goal"),
            ("spl", "SPL"))


def composed(scene: str, learner: str, seed: int, rounds: int, extra: list[str]) -> Any:
    """One run's composed config (``tracking=none``, no evaluation round)."""
    from hcnm_lab.config.composition import compose

    return compose(["tracking=none", f"env={scene}", f"learner={learner}", f"seed={seed}",
                    f"max_rounds={rounds}", "eval_rounds=0", *extra])


def run_file(out: Path, scene: str, learner: str, seed: int, cfg: Any) -> Path:
    """Where one run's rounds are kept: named by its scene, learner, seed and the digest
    of its whole composed config ``cfg`` (:func:`hcnm_lab.tracking.store.config_hash`)."""
    from omegaconf import OmegaConf

    from hcnm_lab.tracking.store import config_hash

    digest = config_hash(OmegaConf.to_container(cfg, resolve=True))[:12]
    return out / "runs" / f"{scene}__{learner}__{seed}__{digest}.csv"


def play(task: tuple[Any, int, str]) -> str:
    """One run's learning rounds (its composed config, rounds, CSV path) into its CSV
    (written whole: a run cut short leaves nothing, and is played again)."""
    from hcnm_lab.config.assemble import assemble
    from hcnm_lab.core.files import write_whole
    from hcnm_lab.runner import run_rounds

    cfg, rounds, path = task
    _, w = assemble(cfg=cfg, record=False)
    summary = run_rounds(w, rounds, 0)
    df = pd.DataFrame([{c: r[f"round/{c}"] for c in COLUMNS} for r in summary["rounds"]])
    df.insert(0, "round", np.arange(1, len(df) + 1))
    write_whole(Path(path), lambda tmp: df.to_csv(tmp, index=False))
    return path


def run_all(scenes: list[str], learners: list[str], seeds: list[int], rounds: int,
            extra: list[str], out: Path, jobs: int) -> pd.DataFrame:
    """Play the runs not yet in ``out`` (progress on stderr), then read them all."""
    (out / "runs").mkdir(parents=True, exist_ok=True)
    tasks = []
    for sc in scenes:
        for le in learners:
            for sd in seeds:
                cfg = composed(sc, le, sd, rounds, extra)
                tasks.append((cfg, rounds, str(run_file(out, sc, le, sd, cfg))))
    todo = [t for t in tasks if not Path(t[-1]).exists()]
    print(f"curves: {len(tasks) - len(todo)} of {len(tasks)} runs on disk; playing "
          f"{len(todo)} on {jobs} processes", file=sys.stderr, flush=True)
    t0 = time.perf_counter()
    if todo:
        with ProcessPoolExecutor(max(1, min(jobs, len(todo)))) as ex:
            for i, path in enumerate(ex.map(play, todo), 1):
                print(f"curves: {i}/{len(todo)} {Path(path).stem} "
                      f"({time.perf_counter() - t0:.0f} s)", file=sys.stderr, flush=True)
    return read_runs([t[-1] for t in tasks])


def read_runs(paths: list[str]) -> pd.DataFrame:
    """The rounds of the runs at ``paths``, with scene, learner and seed columns."""
    frames = []
    for p in paths:
        scene, learner, seed, _ = Path(p).stem.split("__")
        df = pd.read_csv(p)
        df.insert(0, "seed", int(seed))
        df.insert(0, "learner", learner)
        df.insert(0, "scene", scene)
        frames.append(df)
    return pd.concat(frames, ignore_index=True)


def windowed(rounds: pd.DataFrame, measure: str, window: int | None) -> pd.DataFrame:
    """Per scene, learner and seed, the mean of ``measure`` in consecutive windows of
    ``window`` rounds, or (``window`` None) in windows that widen with the round, about
    six a decade (for 300 rounds: 1, 2, 3, 4-5, 6-8, 9-10, 11-12, 13-17, ...: the first
    rounds, the paper's budget, keep their detail on a log axis). A window's x is its
    last round; NaN rounds, such as SPL where the shortest path is unknown, are left out
    of its mean."""
    if window is None:
        top = int(rounds["round"].max())
        edges = np.unique(np.round(np.logspace(0, math.log10(max(top, 2)),
                                               int(6 * math.log10(max(top, 10))) + 1)))
        edges = np.unique(np.append(edges.astype(int), [top, PAPER_ROUNDS]))
        win = np.searchsorted(edges, rounds["round"].to_numpy(), side="left")
    else:
        win = (rounds["round"].to_numpy() - 1) // window
    df = rounds.assign(win=win)
    g = df.groupby(["scene", "learner", "seed", "win"])
    w = g[measure].mean().rename("value").reset_index()
    w["round"] = g["round"].max().to_numpy()
    return w


def curve_table(rounds: pd.DataFrame, window: int) -> pd.DataFrame:
    """One row per scene and learner (see the module docstring)."""
    from hcnm_lab.report.tables import LEARNERS, order

    rows = []
    conv = windowed(rounds, "converged", window)
    for scene in dict.fromkeys(rounds["scene"]):
        for learner in order(rounds.loc[rounds["scene"] == scene, "learner"], LEARNERS):
            r = rounds[(rounds["scene"] == scene) & (rounds["learner"] == learner)]
            last = r[r["round"] > r["round"].max() - window]
            c = conv[(conv["scene"] == scene) & (conv["learner"] == learner)]
            mean = c.groupby("round")["value"].mean()
            half = mean[mean >= 0.5]
            rows.append({
                "scene": scene, "learner": learner, "seeds": r["seed"].nunique(),
                "rounds": int(r["round"].max()),
                f"converged_rounds_1_{PAPER_ROUNDS}": r.loc[r["round"] <= PAPER_ROUNDS,
                                                            "converged"].mean(),
                f"converged_last_{window}": last["converged"].mean(),
                f"success_last_{window}": last["success"].mean(),
                f"spl_last_{window}": last["spl"].mean(),
                "first_window_half_converged": int(half.index[0]) if len(half) else math.nan,
                "sim_hours_per_run": r["sim_time_s"].sum() / 3600 / r["seed"].nunique(),
            })
    return pd.DataFrame(rows)


def table_markdown(table: pd.DataFrame, window: int) -> str:
    """:func:`curve_table` as Markdown."""
    def pct(v):
        return "-" if pd.isna(v) else f"{100 * v:.0f}%"

    def num(v):
        return "-" if pd.isna(v) else f"{v:.2f}"

    head = (f"| scene | learner | seeds | rounds | converged, rounds 1-{PAPER_ROUNDS} | "
            f"converged, last {window} | reached the goal, last {window} | SPL, last {window} "
            f"| rounds to 50% converged | simulated h per run |")
    lines = [head, "|" + "---|" * 10]
    for r in table.to_dict("records"):
        first = r["first_window_half_converged"]
        lines.append(
            f"| {r['scene']} | {r['learner']} | {r['seeds']} | {r['rounds']} | "
            f"{pct(r[f'converged_rounds_1_{PAPER_ROUNDS}'])} | "
            f"{pct(r[f'converged_last_{window}'])} | "
            f"{pct(r[f'success_last_{window}'])} | "
            f"{num(r[f'spl_last_{window}'])} | "
            f"{'never' if pd.isna(first) else f'<= {int(first)}'} | "
            f"{r['sim_hours_per_run']:.1f} |")
    return "\n".join(lines)


def fig_curves(rounds: pd.DataFrame):
    """Per scene: converged share, the share that reached the goal, and SPL against
    rounds (:data:`MEASURES`; windows widening with the round: :func:`windowed`), one line
    per learner: the seeds' mean, their range as its band (drawn by
    :func:`hcnm_lab.figures.charts.curves`)."""
    from hcnm_lab.figures import charts
    from hcnm_lab.report.plots import shown
    from hcnm_lab.report.tables import LEARNERS, order

    scenes = list(dict.fromkeys(rounds["scene"]))
    learners = order(rounds["learner"], LEARNERS)

    def band(w: pd.DataFrame, scene: str, le: str) -> charts.Band | None:
        c = w[(w["scene"] == scene) & (w["learner"] == le)]
        if c.empty:
            return None
        g = c.groupby("round")["value"]
        return charts.Band(g.mean().index.to_numpy(), g.mean().to_numpy(),
                           g.min().to_numpy(), g.max().to_numpy())

    rows = []
    for measure, name in MEASURES:
        w = windowed(rounds, measure, None)
        rows.append((name, {scene: [band(w, scene, le) for le in learners]
                            for scene in scenes}))
    return charts.curves(rows, shown(learners), PAPER_ROUNDS)


def main(argv: list[str] | None = None) -> int:
    """Command line: see the module docstring."""
    a = _parser().parse_args(argv)
    extra = _overrides(a, argv)
    seeds = _checked(a, extra)
    rounds = run_all(a.scenes, a.learners, seeds, a.rounds, extra, a.out, a.jobs)
    _write(rounds, a.window, a.out)
    return 0


def _parser() -> argparse.ArgumentParser:
    """The command line's arguments."""
    p = argparse.ArgumentParser(prog="python -m hcnm_lab.bench curves",
                                description=__doc__.split("\n\n")[0])
    p.add_argument("--learners", nargs="+", default=["hcnm", "cnm", "hrlm"])
    p.add_argument("--scenes", nargs="+", default=["mixed"],
                   help="scene names (options of the env config group)")
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--seed-offset", type=int, default=40_000,
                   help="first seed (fresh seeds: no reported number of the paper's "
                   "study uses 40000 and up below the tuning seeds)")
    p.add_argument("--rounds", type=int, default=200)
    p.add_argument("--window", type=int, default=10)
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    p.add_argument("--out", required=True, type=Path)
    p.add_argument("overrides", nargs="*", help="config overrides for every run")
    return p


def _overrides(a: argparse.Namespace, argv: list[str] | None) -> list[str]:
    """The overrides for every run, in command-line order, those that argparse took
    into ``--scenes`` or ``--learners`` (``key=value``, ``~key``) moved out of them."""
    taken = {x for x in a.scenes + a.learners if "=" in x or x.startswith("~")}
    extra = [x for x in (argv or sys.argv[1:]) if x in taken or x in a.overrides]
    a.scenes, a.learners = _without(a.scenes, taken), _without(a.learners, taken)
    return extra


def _without(names: list[str], taken: set[str]) -> list[str]:
    """``names``, in order, without the overrides in ``taken``."""
    return [x for x in names if x not in taken]


def _checked(a: argparse.Namespace, extra: list[str]) -> list[int]:
    """The seeds to play, once the counts, the seeds and the configs are checked.

    Raises:
        SystemExit: A count below 1, a seed a report uses, or a config that does not
            compose (one line each).
    """
    from hcnm_lab.config.assemble import check_configs
    from hcnm_lab.config.seedsets import check_report_seeds
    from hcnm_lab.core.errors import UserError

    if a.rounds < 1 or a.window < 1 or a.seeds < 1:
        raise SystemExit("curves: --rounds, --window and --seeds must be at least 1")
    seeds = list(range(a.seed_offset, a.seed_offset + a.seeds))
    try:
        check_report_seeds(seeds, "curves")
    except UserError as e:
        raise SystemExit(str(e)) from None
    try:
        check_configs(a.scenes, a.learners, extra)
    except UserError as e:
        raise SystemExit(f"curves: {e}") from None
    return seeds


def _write(rounds: pd.DataFrame, window: int, out: Path) -> None:
    """``curves.md`` (also printed), ``curves.csv`` and ``curves.png`` into ``out``."""
    table = curve_table(rounds, window)
    text = table_markdown(table, window)
    (out / "curves.md").write_text(text + "\n")
    table.to_csv(out / "curves.csv", index=False)
    fig = fig_curves(rounds)
    fig.savefig(out / "curves.png", dpi=110)
    print(text)
    print(f"curves: wrote {out / 'curves.png'}, curves.md, curves.csv", file=sys.stderr)


if __name__ == "__main__":
    sys.exit(main())
