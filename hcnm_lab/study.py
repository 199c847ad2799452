"""``python -m hcnm_lab.study [--out report] [--seeds N] [overrides ...]``: the paper's
whole study in one command.

1. ``python -m hcnm_lab -m +experiment=paper``: HCNM, single CNM and HRLM in the static,
   dynamic, mixed and utrap scenes, 20 seeds each, two jobs at a time (joblib);
2. ``python -m hcnm_lab -m +experiment=transfer seed='range(20)'``: static, then the
   dynamic obstacle added (lambda 0.95), warm-starting, against the dynamic scene from
   scratch at the same lambda, and the ablations (every arm of the preset);
3. ``python -m hcnm_lab -m +experiment=heldout seed='range(20)'``: the three learners on
   the held-out scenes that no tuning used;
4. ``python -m hcnm_lab.report --experiment paper --experiment transfer --experiment
   heldout --out <dir>``.

Each step is the documented command run as a subprocess, so the study is exactly what a
user would type; extra overrides (e.g. ``tracking.uri=...``) go to every sweep.

``python -m hcnm_lab.study --readings [--retuned] [--reading NAME ...] [--out DIR]
[overrides ...]``: the paper's claims under each reading of what the paper leaves open
(docs/readings.md), every reading but those with ``retuned`` unless ``--retuned``:

1. for each reading of conf/experiment/readings.yaml (or each ``--reading``):
   ``python -m hcnm_lab -m +experiment=readings experiment.reading=<name> resume=true``,
   100 fresh seeds (70000-70099), into the MLflow experiment ``readings-<name>``;
   a reading that says ``retuned: <folder>`` (``sectors_min_retuned``, ...) first runs
   ``python -m hcnm_lab.tune learner=<L> <the reading's overrides> --validate`` for HCNM,
   HRLM and the single CNM, one budget each (conf/tune/default.yaml; journals in
   docs/tuning/readings/<folder>, resumed; the chosen values in
   conf/learner/retuned/<folder>), and its sweep runs those values;
2. ``python -m hcnm_lab.report --readings <name> ... --out <dir>``: the grid, claim by
   reading (``readings.md``, ``readings.csv``, ``readings.png``).

Every sweep resumes (``resume=true``): after a kill, the same command plays only the
jobs not yet finished. The overrides go to every sweep, so ``hydra/launcher=ray`` runs
the study on Ray.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from typing import Any


def main(argv: list[str] | None = None) -> int:
    """Command line: see the module docstring."""
    p = argparse.ArgumentParser(prog="python -m hcnm_lab.study")
    p.add_argument("--out", default="report", help="the report's folder")
    p.add_argument("--seeds", type=int, default=None,
                   help="seeds per cell (default 20; with --readings, 100 fresh ones)")
    p.add_argument("--jobs", type=int, default=2, help="joblib workers")
    p.add_argument("--readings", action="store_true",
                   help="the claims under each reading of what the paper leaves open")
    p.add_argument("--reading", action="append", metavar="NAME",
                   help="with --readings: this reading only (repeat for several)")
    p.add_argument("--retuned", action="store_true",
                   help="with --readings: also the readings run with every learner tuned "
                        "again under them (NAME_retuned; the tuner first, resumed)")
    p.add_argument("overrides", nargs="*", help="extra Hydra overrides for every sweep")
    a = p.parse_args(argv)
    if a.readings:
        return _readings(a)
    seeds = f"seed=range({a.seeds or 20})"
    jobs = f"hydra.launcher.n_jobs={a.jobs}"
    steps = [
        ("paper sweep", [sys.executable, "-m", "hcnm_lab", "-m", "+experiment=paper", seeds,
                         jobs, *a.overrides]),
        ("transfer sweep", [sys.executable, "-m", "hcnm_lab", "-m", "+experiment=transfer",
                            seeds, "hydra/launcher=joblib", jobs, *a.overrides]),
        ("held-out sweep", [sys.executable, "-m", "hcnm_lab", "-m", "+experiment=heldout",
                            seeds, jobs, *a.overrides]),
        ("report", [sys.executable, "-m", "hcnm_lab.report", "--experiment", "paper",
                    "--experiment", "transfer", "--experiment", "heldout", "--out", a.out,
                    *_store_args(a.overrides)]),
    ]
    return _steps(steps, a.out)


#: The readings study's seeds: fresh, used by no other reported number and no tuning.
READINGS_SEED_OFFSET = 70_000


def _readings_cfg() -> Any:
    from hcnm_lab.config.composition import compose

    return compose(["+experiment=readings", "tracking=none"])


def known_readings() -> list[str]:
    """The readings conf/experiment/readings.yaml names, in its order."""
    return list(_readings_cfg().experiment.readings)


def _store_args(overrides: list[str]) -> list[str]:
    """The report's ``--tracking-uri`` for the store the sweeps' ``tracking.uri=`` names
    (none: the report's default, as the sweeps')."""
    uri = [o.split("=", 1)[1] for o in overrides if o.startswith("tracking.uri=")]
    return ["--tracking-uri", uri[-1]] if uri else []


def _readings(a: argparse.Namespace) -> int:
    from hcnm_lab.config.experiments import retune_commands
    from hcnm_lab.core.errors import ConfigError

    cfg = _readings_cfg()
    known = list(cfg.experiment.readings)
    try:  # every reading's retune checked before the first step runs
        retunes = {r: retune_commands(cfg, r) for r in known}
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    chosen = a.reading or [r for r in known if a.retuned or not retunes[r]]
    unknown = [r for r in chosen if r not in known]
    if unknown:
        print(f"error: --reading {unknown[0]}: no such reading; readings: "
              f"{', '.join(known)}", file=sys.stderr)
        return 2
    return _steps(_readings_steps(a, chosen, retunes), a.out, "readings.md")


def _readings_steps(a: argparse.Namespace, chosen: list[str],
                    retunes: dict[str, list[list[str]]]) -> list[tuple[str, list[str]]]:
    """The readings study's steps: for each reading of ``chosen``, its tuner's runs (a
    reading with ``retuned``) then its sweep, on the fresh seeds; then the grid."""
    n = a.seeds or 100
    seeds = f"seed=range({READINGS_SEED_OFFSET},{READINGS_SEED_OFFSET + n})"
    launcher = [f"hydra.launcher.n_jobs={a.jobs}"] if not any(
        o.startswith("hydra/launcher=") for o in a.overrides) else []
    # the tuner keeps its trials in the sweeps' store; nothing else of theirs is its
    tracking = [o for o in a.overrides if o.startswith("tracking.")]
    steps = []
    for i, r in enumerate(chosen, 1):
        for cmd in retunes[r]:  # a reading with retuned: its tuner first
            steps.append((f"reading {i} of {len(chosen)}: {r}: tune {cmd[0]}",
                          [sys.executable, "-m", "hcnm_lab.tune", *cmd, *tracking]))
        steps.append((f"reading {i} of {len(chosen)}: {r}",
                      [sys.executable, "-m", "hcnm_lab", "-m", "+experiment=readings",
                       f"experiment.reading={r}", seeds, "resume=true", *launcher,
                       *a.overrides]))
    steps.append(("the grid", [sys.executable, "-m", "hcnm_lab.report", "--readings",
                               *chosen, "--out", a.out, *_store_args(a.overrides)]))
    return steps


def _steps(steps: list[tuple[str, list[str]]], out: str, page: str = "report.md") -> int:
    """Run each (name, command) in order, timed; stop at the first that fails."""
    t_all = time.perf_counter()
    for name, cmd in steps:
        t0 = time.perf_counter()
        print(f"study: {name}: {' '.join(cmd[1:])}", file=sys.stderr, flush=True)
        code = subprocess.call(cmd)
        print(f"study: {name} took {time.perf_counter() - t0:.0f} s (exit {code})",
              file=sys.stderr, flush=True)
        if code != 0:
            return code
    print(f"study: done in {time.perf_counter() - t_all:.0f} s; open {out}/{page}",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
