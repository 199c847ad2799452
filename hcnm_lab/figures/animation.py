"""A logged round as an animation: the robot's trail coloured by the sub-task in charge,
its collisions, and the movers at the logged times (``python -m hcnm_lab.render`` reads
the round from the store and hands it here)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.animation import FuncAnimation, PillowWriter
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle

from hcnm_lab.figures.run import COLLISION_COLOR, body_patch, draw_scene, place_body

#: Trail colour per sub-task (the mover orange and the collision red are taken).
SUBTASK_COLORS = {"static": "#9467bd", "dynamic": "#e377c2", "target": "#17becf",
                  "": "0.6"}


def frame_ticks(n_ticks: int, max_frames: int) -> np.ndarray:
    """Row indices to draw: every row when few, else evenly spaced, always the last."""
    if n_ticks <= max_frames:
        return np.arange(n_ticks)
    idx = np.linspace(0, n_ticks - 1, max_frames).round().astype(int)
    return np.unique(idx)


def round_gif(scene: Any, tr: Any, out: str | Path, *, dt: float, radius: float,
              caption: str, fps: int = 10, max_frames: int = 150) -> Path:
    """Write the GIF of one round to ``out``; returns its path.

    Args:
        scene: The run's scene (its arena, obstacles and movers' tracks).
        tr: The round's trajectory table (x, y, heading, time_s, collision, subtask).
        dt, radius: The run's tick length and robot radius.
        caption: The title's fixed part (``hcnm in mixed, run 1a2b3c4d, round 7``).
    """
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
        title.set_text(f"{caption}: t = {t[i]:.1f} s, collisions {int(hit[: i + 1].sum())}, "
                       f"sub-task {subs[i] or '-'}")
        return [trail, marks, robot, nose, title, *movers]

    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    anim = FuncAnimation(fig, draw, frames=len(rows), blit=False)
    anim.save(str(out), writer=PillowWriter(fps=fps), dpi=80)
    return out


def _movers(ax: Any, scene: Any, pos: np.ndarray, heads: np.ndarray) -> list[Any]:
    """Each mover's body on ``ax``, where it is at the round's first tick."""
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
    present = [s for s in ("static", "dynamic", "target") if s in set(subs)]
    handles = [Line2D([], [], color=SUBTASK_COLORS[s], lw=2, label=f"sub-task: {s}")
               for s in present]
    handles.append(Line2D([], [], ls="", marker="x", color=COLLISION_COLOR, label="collision"))
    if movers:
        handles.append(Line2D([], [], ls="", marker="o", ms=8, color="tab:orange", mec="black",
                              label="dynamic obstacle (now)"))
    return handles
