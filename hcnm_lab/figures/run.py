"""Figures of a run, drawn the way the paper draws them.

:func:`path_figure` overlays the rounds' trajectories on the scene (Figs. 5, 8, 10) and
:func:`probability_figure` shows how the behaviour-path probabilities of each sub-task
evolve over the rounds (Figs. 6, 9). Both take plain data and return a
:class:`matplotlib.figure.Figure` built without ``pyplot``, so nothing global (open
figures, the pyplot backend) survives a call; ``fig.savefig(path)`` renders with Agg.
:class:`RunFigures` draws the same two figures for a run in progress: all but the data
when the run starts, the data when it ends.
"""

from __future__ import annotations

import functools
import io
import math
from collections.abc import Mapping, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.axis import Axis
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, PathPatch
from matplotlib.patches import Polygon as PolygonPatch
from matplotlib.path import Path as MplPath
from matplotlib.spines import Spine
from matplotlib.ticker import MaxNLocator
from matplotlib.transforms import Bbox
from PIL import Image
from shapely.geometry.polygon import orient

from hcnm_lab.core.layout import SceneLayout, scene_layout

#: Colour of collision marks and of the goal region.
COLLISION_COLOR = "#d62728"
GOAL_COLOR = "#2ca02c"
#: Inches added to the path figure's width for the legend beside the arena.
LEGEND_WIDTH_IN = 1.9


def _xy_collision(traj: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """x, y and collision flags from an engine array (n, 6) or a table with columns."""
    if isinstance(traj, Mapping) or hasattr(traj, "columns"):
        x = np.asarray(traj["x"], dtype=float)
        y = np.asarray(traj["y"], dtype=float)
        hit = np.asarray(traj["collision"], dtype=bool) if "collision" in traj else None
    else:
        a = np.asarray(traj, dtype=float).reshape(len(traj), -1)
        x, y = a[:, 1], a[:, 2]
        hit = a[:, 5].astype(bool) if a.shape[1] > 5 else None
    if hit is None:
        hit = np.zeros(len(x), dtype=bool)
    return x, y, hit


def draw_scene(ax: Any, scene: Any) -> None:
    """Arena, static obstacles (their holes open), mover paths and each mover where it
    is at t = 0, start and goal on ``ax``.

    ``scene`` is a :class:`hcnm_lab.core.layout.SceneLayout`, or a
    :class:`hcnm_lab.engine.world.Scene` (drawn through its layout).
    """
    scene = as_layout(scene)
    w, h = float(scene.width), float(scene.height)
    ax.plot([0, w, w, 0, 0], [0, 0, h, h, 0], color="black", lw=1.0)
    for poly in scene.obstacles:
        ax.add_patch(PathPatch(polygon_path(poly), facecolor="0.55", edgecolor="0.2", lw=0.8,
                               zorder=2))
    for i, d in enumerate(scene.dynamic):
        pts = np.asarray(d.waypoints, dtype=float).reshape(-1, 2)
        if d.mode == "loop" and len(pts) > 1:
            pts = np.vstack([pts, pts[:1]])
        ax.plot(pts[:, 0], pts[:, 1], ls="--", color="tab:orange", lw=1.0, zorder=2,
                label="dynamic obstacle path" if i == 0 else None)
        ax.add_patch(body_patch(d.outline, d.start, d.radius, facecolor="tab:orange",
                                alpha=0.5, edgecolor="tab:orange", zorder=2))
    sx, sy, sh = scene.start
    ax.plot([sx], [sy], marker="o", color="tab:blue", ms=7, zorder=5, ls="", label="start")
    ax.annotate("", xy=(sx + 0.5 * math.cos(sh), sy + 0.5 * math.sin(sh)), xytext=(sx, sy),
                arrowprops={"arrowstyle": "->", "color": "tab:blue"}, zorder=5)
    gx, gy = scene.goal
    tol = float(getattr(scene, "goal_tolerance", 0.0) or 0.0)
    if tol > 0:
        ax.add_patch(Circle((gx, gy), tol, facecolor=GOAL_COLOR, alpha=0.3, zorder=4))
    ax.plot([gx], [gy], marker="*", color=GOAL_COLOR, ms=12, zorder=5, ls="", label="goal")
    ax.set_xlim(-0.2, w + 0.2)
    ax.set_ylim(-0.2, h + 0.2)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def as_layout(scene: Any) -> SceneLayout:
    """``scene`` as the :class:`SceneLayout` the figures draw."""
    return scene if isinstance(scene, SceneLayout) else scene_layout(scene)


def polygon_path(poly: Any) -> MplPath:
    """A shapely polygon as a matplotlib path: its shell counter-clockwise, its holes
    clockwise, so either fill rule leaves the holes open."""
    poly = orient(poly, 1.0)
    rings = [np.asarray(r.coords)[:, :2] for r in [poly.exterior, *poly.interiors]]
    codes = [np.r_[MplPath.MOVETO, [MplPath.LINETO] * (len(r) - 2), MplPath.CLOSEPOLY]
             for r in rings]
    return MplPath(np.vstack(rings), np.concatenate(codes))


def body_patch(outline: np.ndarray | None, centre: Sequence[float], radius: float,
               **style: Any) -> Patch:
    """A mover's body: its polygon outline (world vertices), or a disk of ``radius`` at
    ``centre`` when ``outline`` is None. :func:`place_body` moves it."""
    if outline is None:
        return Circle(tuple(centre), float(radius), **style)
    return PolygonPatch(np.asarray(outline), closed=True, **style)


def place_body(patch: Patch, outline: np.ndarray | None, centre: Sequence[float]) -> None:
    """Move a :func:`body_patch` to a new pose: its outline there, or its centre."""
    if outline is None:
        patch.center = tuple(centre)
    else:
        patch.set_xy(outline)


def _path_axes(scene: Any, labels: Sequence[str], evaluation: Sequence[bool], *,
               title: str | None, size: float, collision_entry: bool
               ) -> tuple[Figure, list[tuple[Line2D, Line2D]]]:
    """The path figure without data: the scene, an empty line and an empty collision
    marker series per round (early rounds light, late rounds dark, evaluation black),
    and the legend."""
    aspect = float(scene.height) / float(scene.width)
    fig = Figure(figsize=(size + LEGEND_WIDTH_IN, size * aspect + 0.6))
    ax = fig.add_subplot()
    draw_scene(ax, scene)
    styles = _round_styles(evaluation)
    rounds = []
    for i, name in enumerate(labels):
        color, lw, z = styles[i]
        (line,) = ax.plot([], [], color=color, lw=lw, zorder=z, label=name)
        (hits,) = ax.plot([], [], ls="", marker="x", color=COLLISION_COLOR, ms=4, mew=1.0,
                          zorder=6)
        rounds.append((line, hits))
    if title:
        ax.set_title(title)
    handles, names = _legend_entries(ax, labels, evaluation, collision_entry)
    # beside the arena, not over it: nothing of the scene or the paths is hidden
    ax.legend(handles, names, loc="upper left", bbox_to_anchor=(1.02, 1.0),
              borderaxespad=0.0, fontsize=7)
    # fixed margins: tight_layout would draw the figure twice
    width = size + LEGEND_WIDTH_IN
    fig.subplots_adjust(left=0.6 / width, right=(size - 0.15) / width, bottom=0.09,
                        top=0.93 if title else 0.97)
    return fig, rounds


def _round_styles(evaluation: Sequence[bool]) -> list[tuple[Any, float, int]]:
    """(colour, line width, zorder) of each round's path: learning rounds from light
    (early) to dark (late), evaluation rounds black and over them."""
    cmap = colormaps["viridis"]
    n_learn = sum(not e for e in evaluation)
    styles = []
    k = 0  # learning rounds so far
    for e in evaluation:
        if e:
            styles.append(("black", 1.8, 4))
        else:
            styles.append((cmap(0.15 + 0.75 * k / max(n_learn - 1, 1)), 1.0, 3))
            k += 1
    return styles


def _legend_entries(ax: Any, labels: Sequence[str], evaluation: Sequence[bool],
                    collision_entry: bool) -> tuple[list[Any], list[str]]:
    """The path figure's legend: every entry of ``ax``, but of many rounds only the
    first and the last learning round, and the collision marker if asked."""
    handles, names = ax.get_legend_handles_labels()
    learn = [i for i, e in enumerate(evaluation) if not e]
    if len(names) > 14 and learn:  # many rounds: keep first, last and the markers readable
        handles, names = _thinned(handles, names, (labels[learn[0]], labels[learn[-1]]))
    if collision_entry:
        handles.append(Line2D([], [], ls="", marker="x", color=COLLISION_COLOR, ms=4, mew=1.0))
        names.append("collision")
    return handles, names


def _thinned(handles: list[Any], names: list[str], kept: tuple[str, str]
             ) -> tuple[list[Any], list[str]]:
    """The legend entries without those of rounds (``round <n>``) other than ``kept``."""
    keep = [j for j, nm in enumerate(names) if not nm.startswith("round ") or nm in kept]
    return [handles[j] for j in keep], [names[j] for j in keep]


def path_figure(scene: Any, trajectories: Sequence[Any], *,
                labels: Sequence[str] | None = None,
                evaluation: Sequence[bool] | None = None,
                title: str | None = None, size: float = 6.0) -> Figure:
    """The rounds' paths overlaid on the scene, collisions marked (Figs. 5, 8, 10).

    Args:
        scene: The scene (see :func:`draw_scene`).
        trajectories: One per round: an engine trajectory array (tick, x, y, heading,
            decision, collision) or a table with ``x``, ``y`` and ``collision`` columns
            (a pandas DataFrame or a dict of arrays).
        labels: Legend label per trajectory (default ``round 1``, ``round 2``, ...).
        evaluation: Per trajectory, True for greedy evaluation rounds (drawn black).
        title: Axes title.
        size: Figure width in inches.

    Returns:
        The figure; early rounds are light, late rounds dark.
    """
    n = len(trajectories)
    data = [_xy_collision(t) for t in trajectories]
    fig, rounds = _path_axes(
        scene, list(labels) if labels is not None else [f"round {i + 1}" for i in range(n)],
        list(evaluation) if evaluation is not None else [False] * n, title=title, size=size,
        collision_entry=any(hit.any() for _, _, hit in data))
    for artists, xyh in zip(rounds, data, strict=True):
        _set_round(artists, *xyh)
    return fig


def _set_round(artists: tuple[Line2D, Line2D], x: np.ndarray, y: np.ndarray,
               hit: np.ndarray) -> None:
    """A round's path and its collision marks."""
    line, hits = artists
    line.set_data(x, y)
    hits.set_data(x[hit], y[hit])


def _probability_axes(paths: Mapping[str, Sequence[str]], first_round: int,
                      last_round: int, *, title: str | None
                      ) -> tuple[Figure, dict[tuple[str, str], Line2D], dict[str, Any]]:
    """The probability figure without data: a panel per sub-task with an empty line per
    behaviour path and its legend; returns the lines by (sub-task, path) and the panel
    titles by sub-task."""
    n = max(len(paths), 1)
    fig = Figure(figsize=(4.2 * n, 4.1))
    lines: dict[tuple[str, str], Line2D] = {}
    heads: dict[str, Any] = {}
    if not paths:
        ax = fig.add_subplot()
        ax.text(0.5, 0.5, "no decisions recorded", ha="center", va="center")
        ax.set_axis_off()
        return fig, lines, heads
    first = None
    for j, (sub, names) in enumerate(paths.items()):
        ax = fig.add_subplot(1, n, j + 1, sharey=first)
        first = first or ax
        for p in names:
            (lines[sub, p],) = ax.plot([], [], marker="o", ms=3, lw=1.2, label=p)
        heads[sub] = ax.set_title(sub, fontsize=9)
        ax.set_xlabel("round")
        ax.set_xlim(first_round - 0.5, last_round + 0.5)
        ax.xaxis.set_major_locator(MaxNLocator(nbins=6, integer=True))
        if j == 0:
            ax.set_ylabel("path probability (Eq. 4)")
            ax.set_ylim(-0.03, 1.03)
            ax.set_yticks([0.0, 0.25, 0.5, 0.75, 1.0])
        else:
            ax.tick_params(labelleft=False)
        ax.grid(alpha=0.3)
        # under the panel, not over its lines
        ax.legend(fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.22), ncol=3,
                  handlelength=1.2, labelspacing=0.2, columnspacing=1.0)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.subplots_adjust(left=0.2 / n + 0.02, right=0.99, bottom=0.3,
                        top=0.83 if title else 0.88, wspace=0.08)
    return fig, lines, heads


def _set_lines(lines: Mapping[tuple[str, str], Line2D],
               history: Sequence[Mapping[str, Mapping[str, float]]], xs: Sequence[int]) -> None:
    """Each behaviour path's probability over the rounds (NaN where it is missing)."""
    for (sub, p), line in lines.items():
        line.set_data(xs, [float(h.get(sub, {}).get(p, math.nan)) for h in history])


def _set_heads(heads: Mapping[str, Any], states: Sequence[Mapping[str, str]] | None) -> bool:
    """Each panel's title: its sub-task and the last state given for it. True if any
    title changed."""
    changed = False
    for sub, head in heads.items():
        last = next((s.get(sub) for s in reversed(states or []) if s.get(sub)), None)
        text = sub if last is None else f"{sub}\n{last}"
        changed |= head.get_text() != text
        head.set_text(text)
    return changed


def probability_figure(history: Sequence[Mapping[str, Mapping[str, float]]], *,
                       rounds: Sequence[int] | None = None,
                       states: Sequence[Mapping[str, str]] | None = None,
                       title: str | None = None) -> Figure:
    """Behaviour-path probability per sub-task across rounds (Figs. 6, 9).

    Args:
        history: Per round, sub-task -> {behaviour path -> probability} (Eq. 4), e.g.
            :attr:`hcnm_lab.runner.RoundResult.path_probs`. A sub-task missing from a
            round leaves a gap.
        rounds: The x value of each entry (default 1, 2, ...).
        states: Per round, sub-task -> description of the state the probabilities are
            for; the last round's is shown under each panel title.
        title: Figure title.

    Returns:
        One panel per sub-task, one line per behaviour path.
    """
    xs = list(rounds) if rounds is not None else list(range(1, len(history) + 1))
    paths: dict[str, list[str]] = {}
    for h in history:
        for sub, probs in h.items():
            have = paths.setdefault(sub, [])
            have += [p for p in probs if p not in have]
    fig, lines, heads = _probability_axes(paths, min(xs, default=1), max(xs, default=1),
                                          title=title)
    _set_lines(lines, history, xs)
    _set_heads(heads, states)
    return fig


class RunFigures:
    """A run's two figures, drawn while it goes.

    Everything but the data (scene, axes, ticks, grid, legends) is drawn when the run
    starts; each round is drawn over that as soon as nothing below it can still change;
    what is left when the run ends (the evaluation rounds, the markers above them) takes
    a few milliseconds instead of the whole figure. Matplotlib's own blitting (animated
    artists, ``copy_from_bbox``, ``draw_artist``) does it, in the order a plain draw
    would, so the pixels are those of :func:`path_figure` and :func:`probability_figure`
    (a test compares them). A run that ends with other rounds than announced
    (interrupted, failed) is drawn the plain way.

    Args:
        scene: The scene (see :func:`draw_scene`).
        paths: Sub-task -> its behaviour paths, in legend order.
        steps: (step, evaluation) of every round the run will play.
        title: Title of both figures.
        dpi: Resolution of the saved PNGs.
    """

    def __init__(self, scene: Any, paths: Mapping[str, Sequence[str]],
                 steps: Sequence[tuple[int, bool]], *, title: str | None = None,
                 dpi: float = 80):
        self.scene, self.title, self.dpi = scene, title, dpi
        self.steps = [(int(s), bool(e)) for s, e in steps]
        self.paths = {k: list(v) for k, v in paths.items()}
        self._learning = [s for s, e in self.steps if not e]
        self._key = (_scene_key(scene), tuple((k, tuple(v)) for k, v in self.paths.items()),
                     tuple(self.steps), float(dpi))
        # the runs of a sweep share a layout: drawn once per process, reused when free
        self._d = _LAYOUTS.pop(self._key, None) or _Layout(scene, self.paths, self.steps, dpi)
        self._d.reset(title or "")
        self._added: list[tuple[int, bool]] = []
        self._xyh: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        # learning rounds with probabilities: their steps, probabilities and states
        self._xs: list[int] = []
        self._probs: list[Mapping[str, Mapping[str, float]]] = []
        self._states: list[Mapping[str, str]] = []
        self._planned = True

    def add(self, step: int, evaluation: bool, trajectory: Any,
            probs: Mapping[str, Mapping[str, float]] | None = None,
            states: Mapping[str, str] | None = None) -> None:
        """One finished round: its trajectory (see :func:`path_figure`) and, for a
        learning round, its path probabilities and the states they are for."""
        i = len(self._added)
        self._added.append((int(step), bool(evaluation)))
        xyh = _xy_collision(trajectory)
        self._xyh.append(xyh)
        if probs and not evaluation:
            self._xs.append(int(step))
            self._probs.append(dict(probs))
            self._states.append(dict(states or {}))
        self._planned = self._planned and self._as_announced(i, probs)
        if not self._planned:
            return
        d = self._d
        _set_round(d.rounds[i], *xyh)
        d.layers[0].final(d.rounds[i])
        if not evaluation and step == self._learning[-1]:  # the last learning round
            self._draw_probabilities()

    def _as_announced(self, i: int, probs: Mapping[str, Mapping[str, float]] | None
                      ) -> bool:
        """Whether the ``i``-th round added is the ``i``-th announced, with no
        unannounced path among its ``probs``."""
        return (i < len(self.steps) and self._added[i] == self.steps[i]
                and all(set(ps) <= set(self.paths.get(sub, ()))
                        for sub, ps in (probs or {}).items()))

    def _draw_probabilities(self) -> None:
        """The probability figure's data, once the last learning round is in."""
        d = self._d
        # the panel titles show the last states: drawn once, now that they are known
        if _set_heads(d.heads, self._states):
            d.layers[1].retext()
        _set_lines(d.lines, self._probs, self._xs)
        d.layers[1].final(list(d.lines.values()))

    def save(self, out: str | Path) -> list[Path]:
        """Write ``paths.png`` and ``path_probabilities.png`` to folder ``out``."""
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        files = [out / "paths.png", out / "path_probabilities.png"]
        if self._planned and self._added == self.steps:
            for path, layer in zip(files, self._d.layers, strict=True):
                layer.save(path)
            _LAYOUTS[self._key] = self._d
            while len(_LAYOUTS) > MAX_LAYOUTS:
                _LAYOUTS.pop(next(iter(_LAYOUTS)))
            return files
        path_figure(self.scene, [{"x": x, "y": y, "collision": h} for x, y, h in self._xyh],
                    labels=[_label(s, e) for s, e in self._added],
                    evaluation=[e for _, e in self._added],
                    title=self.title).savefig(files[0], dpi=self.dpi)
        if not self._probs:
            return files[:1]
        probability_figure(self._probs, rounds=self._xs, states=self._states,
                           title=self.title).savefig(files[1], dpi=self.dpi)
        return files


class _Layout:
    """The two figures of :class:`RunFigures` without a run's data, ready to draw on;
    their titles are drawn with the data, so runs of one scene and plan share them."""

    def __init__(self, scene: Any, paths: Mapping[str, Sequence[str]],
                 steps: Sequence[tuple[int, bool]], dpi: float):
        learning = [s for s, e in steps if not e]
        path_fig, self.rounds = _path_axes(
            scene, [_label(s, e) for s, e in steps], [e for _, e in steps],
            title=" ", size=6.0, collision_entry=True)
        prob_fig, self.lines, self.heads = _probability_axes(
            paths, min(learning, default=1), max(learning, default=1), title=" ")
        self.titles = [path_fig.axes[0].title, prob_fig.suptitle(" ", fontsize=10)]
        self.layers = [
            _Layer(path_fig, [a for r in self.rounds for a in r], self.titles[:1], dpi),
            _Layer(prob_fig, list(self.lines.values()),
                   [self.titles[1], *self.heads.values()], dpi)]

    def reset(self, title: str) -> None:
        """Back to no data, with ``title`` on both figures."""
        _set_heads(self.heads, None)
        for layer, t in zip(self.layers, self.titles, strict=True):
            t.set_text(title)
            layer.reset()


#: Layouts kept for reuse (scenes x learners of a sweep).
MAX_LAYOUTS = 16
_LAYOUTS: dict[tuple, _Layout] = {}


def _scene_key(scene: Any) -> tuple:
    """What the figures show of a scene, as a hashable value."""
    scene = as_layout(scene)
    return (float(scene.width), float(scene.height),
            tuple(p.wkb for p in scene.obstacles), tuple(map(float, scene.start)),
            tuple(map(float, scene.goal)), float(scene.goal_tolerance),
            tuple((np.asarray(d.waypoints, dtype=float).tobytes(), float(d.radius), d.mode,
                   tuple(d.start), None if d.outline is None else d.outline.tobytes())
                  for d in scene.dynamic))


def _label(step: int, evaluation: bool) -> str:
    return f"{'eval' if evaluation else 'round'} {step}"


class _Layer:
    """One figure drawn in stages (see :class:`RunFigures`).

    The ``data`` artists, and what lies over them, are held back and drawn in
    ``zorder`` as far as the first one that may still change. The ``texts`` (titles
    over the axes, which may change with every round) live in the strip above the
    axes, where nothing else is drawn: they are drawn again over a clean copy of that
    strip whenever they change, so the last round only draws what it changed."""

    def __init__(self, fig: Figure, data: Sequence[Any], texts: Sequence[Any],
                 dpi: float):
        self.fig, self.texts = fig, list(texts)
        self.canvas = FigureCanvasAgg(fig)
        fig.set_dpi(dpi)
        self.held = _held_back(fig, data, self.canvas.get_renderer())
        self.all = {id(a) for a in data}
        for a in (*self.held, *self.texts):
            a.set_animated(True)
        self.canvas.draw()
        self.empty = self.canvas.copy_from_bbox(fig.bbox)
        top = max(ax.bbox.y1 for ax in fig.axes) + 2  # clear of the top spines
        self.strip = self.canvas.copy_from_bbox(
            Bbox.from_extents(fig.bbox.x0, top, fig.bbox.x1, fig.bbox.y1))
        self.reset()

    png: Future | None = None
    #: The texts changed since they were last drawn.
    stale = False

    def reset(self) -> None:
        """Back to the drawing without the held-back artists; the texts as they are."""
        self.canvas.restore_region(self.empty)
        self.drawn, self.png = 0, None
        self.pending = set(self.all)
        self.retext()

    def retext(self) -> None:
        """Draw the texts again, as they are then: before the next artist is drawn or
        the figure is complete. Text is the dearest thing drawn here (a title took 2.7
        ms under cProfile), and the probability panels' titles change again before any
        of their lines can be drawn."""
        self.stale = True
        self._advance()

    def _draw_texts(self) -> None:
        self.canvas.restore_region(self.strip)
        for t in self.texts:
            self.fig.draw_artist(t)
        self.stale = False

    def final(self, artists: Sequence[Any]) -> None:
        """These artists will not change any more: draw what can be drawn."""
        self.pending -= {id(a) for a in artists}
        self._advance()

    def save(self, path: Path) -> None:
        """Draw the rest and write the PNG."""
        self.pending.clear()
        self._advance()
        path.write_bytes(self.png.result())

    def _advance(self) -> None:
        k = self._drawable()
        complete = k == len(self.held) and not self.pending
        if self.stale and (k > self.drawn or complete):
            self._draw_texts()
        if k > self.drawn:
            for a in self.held[self.drawn:k]:  # over what the canvas holds
                self.fig.draw_artist(a)
            self.drawn = k
        if complete and self.png is None:
            # complete: encode now, on a thread (zlib lets go of the GIL), while the run
            # may still be going
            pixels = Image.fromarray(np.array(self.canvas.buffer_rgba()))
            self.png = _encoder().submit(_png, pixels)

    def _drawable(self) -> int:
        """How many of the held-back artists can be drawn: those before the first that
        may still change."""
        k = self.drawn
        while k < len(self.held) and id(self.held[k]) not in self.pending:
            k += 1
        return k


@functools.cache
def _encoder() -> ThreadPoolExecutor:
    return ThreadPoolExecutor(1, thread_name_prefix="hcnm-png")


def _png(image: Image.Image) -> bytes:
    out = io.BytesIO()
    image.save(out, format="png", compress_level=3)  # 30% faster than 6, 4% larger
    return out.getvalue()


def _held_back(fig: Figure, data: Sequence[Any], renderer: Any) -> list[Any]:
    """What a staged draw of ``fig`` holds back, in drawing order: the ``data`` artists
    and every other artist of their axes at or above their lowest ``zorder`` that
    overlaps the axes (markers, arrows). Not the axes' spines and axis: ticks and grid
    lie under the data in a plain draw too; nor a legend beside the axes, nor a title
    above them."""
    held: list[Any] = []
    for ax in fig.axes:
        mine = [a for a in data if a.axes is ax]
        if mine:
            held += [a for a in _over_data(ax, mine, renderer) if a not in held]
    return sorted(held, key=lambda a: a.get_zorder())  # stable, like Axes.draw


def _over_data(ax: Any, mine: Sequence[Any], renderer: Any) -> list[Any]:
    """The artists of ``ax`` a staged draw holds back for its data ``mine``: the data,
    and the others at or above the data's lowest ``zorder`` that overlap the axes
    (neither the axes' background nor its spines and axis)."""
    z = min(a.get_zorder() for a in mine)
    box = ax.get_window_extent(renderer)
    return [a for a in ax.get_children()
            if a.get_zorder() >= z and a is not ax.patch and not isinstance(a, Axis | Spine)
            and (a in mine or a.get_window_extent(renderer).overlaps(box))]
