"""Watch a logged round: ``python -m hcnm_lab.render --run <mlflow run id> --round <n>
--out <file.gif> [--tracking-uri <uri>]``.

The animation is rebuilt from what the run logged, nothing is simulated again: the scene
from its resolved config (``config.yaml`` artifact, else its params), the robot's path
from the round's trajectory artifact (``trajectories/round_NNN.parquet``), and the movers
(disks or polygon bodies) from the scene's own tracks at the logged times. The trail is coloured by
the sub-task in charge; collisions are marked where the robot was on the tick before the
impact (the logged row of a collision holds the restored position).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from hcnm_lab.core.errors import UserError, one_line_errors


def animate(run_id: str, step: int, out: str | Path, uri: str | None = None,
            fps: int = 10, max_frames: int = 150) -> Path:
    """Write the GIF of round ``step`` of run ``run_id`` to ``out``; returns its path.

    Raises:
        ReportError: The run or its trajectory for that round is not in the store.
    """
    from hcnm_lab.figures.animation import round_gif
    from hcnm_lab.report.runs import run_scene, trajectories

    cfg = _stored_config(run_id, uri)
    scene = run_scene(run_id, uri, cfg)
    trace = trajectories(run_id, uri, steps=[step])[0]
    kind = "evaluation round" if trace.evaluation else "round"
    learner = _setting(cfg, "learner", "name", "?")
    env = _setting(cfg, "env", "name", "?")
    return round_gif(scene, trace.table, out, dt=float(_setting(cfg, "sim", "dt", 0.1)),
                     radius=float(_setting(cfg, "robot", "radius", 0.25)),
                     caption=f"{learner} in {env}, run {run_id[:8]}, {kind} {step}",
                     fps=fps, max_frames=max_frames)


def _stored_config(run_id: str, uri: str | None) -> dict[str, Any]:
    """The run's resolved config (:func:`hcnm_lab.report.runs.run_config`).

    Raises:
        ReportError: The run is not in the store.
        UserError: The run's stored config was refused (:mod:`hcnm_lab.core.files`).
    """
    from hcnm_lab.report.runs import ReportError, run_config

    try:
        return run_config(run_id, uri)
    except UserError:  # the run's stored config refused (hcnm_lab.core.files)
        raise
    except Exception as e:
        raise ReportError(f"run {run_id}: not found in the store "
                          f"({type(e).__name__}: {str(e).splitlines()[0]})") from None


def _setting(cfg: dict[str, Any], group: str, key: str, default: Any) -> Any:
    """``cfg[group][key]``, or ``default`` where the config has no such group or key."""
    return (cfg.get(group) or {}).get(key, default)


@one_line_errors
def main(argv: list[str] | None = None) -> int:
    """Command line: see the module docstring."""
    p = argparse.ArgumentParser(prog="python -m hcnm_lab.render",
                                description="Animate one logged round as a GIF.")
    p.add_argument("--run", required=True, help="MLflow run id")
    p.add_argument("--round", type=int, required=True,
                   help="round number (step); evaluation rounds follow the learning rounds")
    p.add_argument("--out", required=True, help="output .gif")
    p.add_argument("--tracking-uri", help="MLflow store; default $MLFLOW_TRACKING_URI, "
                   "else sqlite:///<cwd>/mlflow.db")
    p.add_argument("--fps", type=int, default=10)
    p.add_argument("--max-frames", type=int, default=150,
                   help="at most this many frames, evenly spaced over the round")
    a = p.parse_args(argv)
    path = animate(a.run, a.round, a.out, a.tracking_uri, a.fps, a.max_frames)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
