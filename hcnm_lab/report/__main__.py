"""``python -m hcnm_lab.report --experiment <name> [--sweep <id>] [--tracking-uri <uri>]
--out <dir>``: the comparison report of the runs in MLflow (see
:mod:`hcnm_lab.report.report`). A missing store, experiment or sweep is one line on
stderr and exit status 2; a report that cannot be written (a full disk) is one line and
exit status 1, and leaves the ``--out`` folder as it was.

``python -m hcnm_lab.report --readings <reading> ... --out <dir>``: the grid of the paper's
claims under each reading (:mod:`hcnm_lab.report.readings`).
"""

from __future__ import annotations

import argparse
import sys
import time

from hcnm_lab.core.errors import one_line_errors


@one_line_errors
def main(argv: list[str] | None = None) -> int:
    """Command line: see the module docstring."""
    p = argparse.ArgumentParser(
        prog="python -m hcnm_lab.report",
        description="Summary table, the paper's claims with verdicts, and figures, from "
                    "the runs of one or more MLflow experiments.")
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("--experiment", action="append",
                      help="MLflow experiment name (repeat to join, e.g. paper and transfer)")
    what.add_argument("--readings", nargs="+", metavar="READING",
                      help="the grid of the claims under these readings (experiments "
                           "readings-<reading>; python -m hcnm_lab.study --readings)")
    p.add_argument("--sweep", help="only the runs of this sweep id (tag sweep_id)")
    p.add_argument("--tracking-uri", help="MLflow store; default $MLFLOW_TRACKING_URI, "
                   "else sqlite:///<cwd>/mlflow.db")
    p.add_argument("--out", required=True, help="folder for report.md, CSVs and PNGs")
    p.add_argument("--no-figures", action="store_true", help="tables and claims only")
    a = p.parse_args(argv)

    from hcnm_lab.report.report import write_report

    t0 = time.perf_counter()
    if a.readings:
        return _readings(a, t0)
    try:
        res = write_report(a.experiment, a.out, a.tracking_uri, a.sweep,
                           figures=not a.no_figures)
    except OSError as e:  # a full disk, say: the report folder is left as it was
        from hcnm_lab.core.errors import os_line

        print(f"error: report: {os_line(e, 'the report not written')}; {a.out} is left as "
              "it was", file=sys.stderr)
        return 1
    for prob in res.problems:
        print(f"warning: {prob}", file=sys.stderr)
    print(f"report of {len(res.runs)} runs ({len(res.summary)} scene/learner groups, "
          f"{len(res.figures)} figures) in {a.out}/report.md "
          f"({time.perf_counter() - t0:.1f} s)")
    return 0


def _readings(a: argparse.Namespace, t0: float) -> int:
    from hcnm_lab.report.readings import robust, write_readings

    try:
        grid = write_readings(a.readings, a.out, a.tracking_uri, figure=not a.no_figures)
    except OSError as e:
        from hcnm_lab.core.errors import os_line

        print(f"error: report: {os_line(e, 'the grid not written')}", file=sys.stderr)
        return 1
    rb = robust(grid)
    print(f"grid of {len(rb)} claims under {grid['reading'].nunique()} readings "
          f"({int(rb['robust'].sum())} with the same verdict under every one) in "
          f"{a.out}/readings.md ({time.perf_counter() - t0:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
