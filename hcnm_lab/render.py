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
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from hcnm_lab.errors import UserError, one_line_errors

#: Trail colour per sub-task (the mover orange and the collision red are taken).
SUBTASK_COLORS = {"static": "#9467bd", "dynamic": "#e377c2", "target": "#17becf",
                  "": "0.6"}


def frame_ticks(n_ticks: int, max_frames: int) -> np.ndarray:
    """Row indices to draw: every row when few, else evenly spaced, always the last."""
    if n_ticks <= max_frames:
        return np.arange(n_ticks)
    idx = np.linspace(0, n_ticks - 1, max_frames).round().astype(int)
    return np.unique(idx)


def animate(run_id: str, step: int, out: str | Path, uri: str | None = None,
            fps: int = 10, max_frames: int = 150) -> Path:
    """Write the GIF of round ``step`` of run ``run_id`` to ``out``; returns its path.

    Raises:
        ReportError: The run or its trajectory for that round is not in the store.
    """
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    from hcnm_lab.figures import COLLISION_COLOR, draw_scene, place_body
    from hcnm_lab.report.runs import run_scene, trajectories

    cfg = _stored_config(run_id, uri)
    scene = run_scene(run_id, uri, cfg)
    trace = trajectories(run_id, uri, steps=[step])[0]
    tr = trace.table
    dt = float(_setting(cfg, "sim", "dt", 0.1))
    radius = float(_setting(cfg, "robot", "radius", 0.25))
    x, y = tr["x"].to_numpy(float), tr["y"].to_numpy(float)
    head = tr["heading"].to_numpy(float)
    t = tr["time_s"].to_numpy(float)
    hit = tr["collision"].to_numpy(bool)
    subs = tr["subtask"].fillna("").astype(str).to_numpy()
    ticks = np.rint(t / dt).astype(int)
    pos, heads = scene.dynamic_tracks(int(ticks.max()) if len(ticks) else 0, dt)
    # where each collision happened: the row before it (at most one tick's travel away)
    hx = np.where(hit, np.roll(x, 1), np.nan)
    hy = np.where(hit, np.roll(y, 1), np.nan)
    seg = np.stack([np.column_stack([x[:-1], y[:-1]]), np.column_stack([x[1:], y[1:]])], 1)
    seg_ok = ~hit[1:]  # no line across the jump back to the restored position
    seg_col = [SUBTASK_COLORS.get(s, "0.6") for s in subs[1:]]

    fig = Figure(figsize=(6.2, 6.2 * scene.height / scene.width + 0.5))
    ax = fig.add_subplot()
    draw_scene(ax, scene)
    trail = LineCollection([], linewidths=1.6, zorder=3)
    ax.add_collection(trail)
    marks, = ax.plot([], [], ls="", marker="x", color=COLLISION_COLOR, ms=6, mew=1.5,
                     zorder=6)
    robot = Circle((x[0], y[0]), radius, facecolor="tab:blue", alpha=0.6, zorder=5)
    ax.add_patch(robot)
    nose, = ax.plot([], [], color="black", lw=1.5, zorder=6)
    movers = _movers(ax, scene, pos, heads)
    ax.legend(handles=_legend_handles(subs, bool(movers)), loc="upper left", fontsize=7,
              framealpha=0.85)
    kind = "evaluation round" if trace.evaluation else "round"
    learner = _setting(cfg, "learner", "name", "?")
    env = _setting(cfg, "env", "name", "?")
    title = ax.set_title("", fontsize=9)
    fig.tight_layout()
    rows = frame_ticks(len(tr), max_frames)

    def draw(k: int) -> list[Any]:
        i = int(rows[k])
        keep = np.flatnonzero(seg_ok[:i])
        trail.set_segments(seg[keep])
        trail.set_color([seg_col[j] for j in keep])
        marks.set_data(hx[: i + 1][hit[: i + 1]], hy[: i + 1][hit[: i + 1]])
        robot.center = (x[i], y[i])
        nose.set_data([x[i], x[i] + 1.6 * radius * math.cos(head[i])],
                      [y[i], y[i] + 1.6 * radius * math.sin(head[i])])
        k = min(ticks[i], len(pos) - 1)
        for j, (c, d) in enumerate(zip(movers, scene.dynamic, strict=True)):
            place_body(c, d.outline_at(*pos[k, j], heads[k, j]), pos[k, j])
        title.set_text(f"{learner} in {env}, run {run_id[:8]}, {kind} {step}: "
                       f"t = {t[i]:.1f} s, collisions {int(hit[: i + 1].sum())}, "
                       f"sub-task {subs[i] or '-'}")
        return [trail, marks, robot, nose, title, *movers]

    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    anim = FuncAnimation(fig, draw, frames=len(rows), blit=False)
    anim.save(str(out), writer=PillowWriter(fps=fps), dpi=80)
    return out


def _stored_config(run_id: str, uri: str | None) -> dict[str, Any]:
    """The run's resolved config (:func:`hcnm_lab.report.runs.run_config`).

    Raises:
        ReportError: The run is not in the store.
        UserError: The run's stored config was refused (:mod:`hcnm_lab.files`).
    """
    from hcnm_lab.report.runs import ReportError, run_config

    try:
        return run_config(run_id, uri)
    except UserError:  # the run's stored config refused (hcnm_lab.files)
        raise
    except Exception as e:
        raise ReportError(f"run {run_id}: not found in the store "
                          f"({type(e).__name__}: {str(e).splitlines()[0]})") from None


def _setting(cfg: dict[str, Any], group: str, key: str, default: Any) -> Any:
    """``cfg[group][key]``, or ``default`` where the config has no such group or key."""
    return (cfg.get(group) or {}).get(key, default)


def _movers(ax: Any, scene: Any, pos: np.ndarray, heads: np.ndarray) -> list[Any]:
    """Each mover's body on ``ax``, where it is at the round's first tick."""
    from hcnm_lab.figures import body_patch

    movers = []
    for j, d in enumerate(scene.dynamic):
        c = body_patch(d.outline_at(*pos[0, j], heads[0, j]), pos[0, j], d.radius,
                       facecolor="tab:orange", edgecolor="black", zorder=5)
        ax.add_patch(c)
        movers.append(c)
    return movers


def _legend_handles(subs: np.ndarray, movers: bool) -> list[Any]:
    """The legend: the trail's colour for each sub-task that was in charge, the
    collision mark, and the movers' body if there are ``movers``."""
    from matplotlib.lines import Line2D

    from hcnm_lab.figures import COLLISION_COLOR

    present = [s for s in ("static", "dynamic", "target") if s in set(subs)]
    handles = [Line2D([], [], color=SUBTASK_COLORS[s], lw=2, label=f"sub-task: {s}")
               for s in present]
    handles.append(Line2D([], [], ls="", marker="x", color=COLLISION_COLOR, label="collision"))
    if movers:
        handles.append(Line2D([], [], ls="", marker="o", ms=8, color="tab:orange", mec="black",
                              label="dynamic obstacle (now)"))
    return handles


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
