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
user would type; extra overrides (e.g. ``tracking.uri=...``) go to both sweeps.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time


def main(argv: list[str] | None = None) -> int:
    """Command line: see the module docstring."""
    p = argparse.ArgumentParser(prog="python -m hcnm_lab.study")
    p.add_argument("--out", default="report", help="the report's folder")
    p.add_argument("--seeds", type=int, default=20)
    p.add_argument("--jobs", type=int, default=2, help="joblib workers")
    p.add_argument("overrides", nargs="*", help="extra Hydra overrides for both sweeps")
    a = p.parse_args(argv)
    seeds = f"seed=range({a.seeds})"
    jobs = f"hydra.launcher.n_jobs={a.jobs}"
    uri = [o.split("=", 1)[1] for o in a.overrides if o.startswith("tracking.uri=")]
    steps = [
        ("paper sweep", [sys.executable, "-m", "hcnm_lab", "-m", "+experiment=paper", seeds,
                         jobs, *a.overrides]),
        ("transfer sweep", [sys.executable, "-m", "hcnm_lab", "-m", "+experiment=transfer",
                            seeds, "hydra/launcher=joblib", jobs, *a.overrides]),
        ("held-out sweep", [sys.executable, "-m", "hcnm_lab", "-m", "+experiment=heldout",
                            seeds, jobs, *a.overrides]),
        ("report", [sys.executable, "-m", "hcnm_lab.report", "--experiment", "paper",
                    "--experiment", "transfer", "--experiment", "heldout", "--out", a.out,
                    *(["--tracking-uri", uri[0]] if uri else [])]),
    ]
    t_all = time.perf_counter()
    for name, cmd in steps:
        t0 = time.perf_counter()
        print(f"study: {name}: {' '.join(cmd[1:])}", file=sys.stderr, flush=True)
        code = subprocess.call(cmd)
        print(f"study: {name} took {time.perf_counter() - t0:.0f} s (exit {code})",
              file=sys.stderr, flush=True)
        if code != 0:
            return code
    print(f"study: done in {time.perf_counter() - t_all:.0f} s; open {a.out}/report.md",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
