"""Shortest collision-free paths: the denominator of ``path_ratio`` (docs/model.md §6) and
the check that a scene's goal can be reached at all (:mod:`hcnm_lab.config.validate`).

A measurement of the scene, not part of the simulation, so it lives outside the engine
(which imports simpy, shapely and numpy only) and may use scipy's graph search.

The robot's centre must stay in the free region of the obstacles inflated by the body
radius plus d_s (:meth:`Scene.free_region`). The shortest path in a polygonal region bends
only at the region's reflex vertices, so it is found on a visibility graph whose nodes are
the start, the goal and those vertices, with Dijkstra over the visible pairs.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from shapely.geometry.polygon import orient

from hcnm_lab.engine.world import Scene

#: The edge test uses the free region grown by this much (metres), so that segments
#: running along its boundary or grazing one of its vertices count as visible despite
#: rounding. It is far below the buffer's own approximation error (~0.4 mm).
VISIBILITY_SLACK = 1e-7
#: Candidate vertex pairs tested per block (bounds the memory of the edge test).
PAIR_BLOCK = 1 << 20
#: Graphs with more nodes than this are not solved (the pair test is quadratic): the
#: paper's scenes have a few hundred, the 1000-obstacle benchmark ~70 000.
MAX_NODES = 5000
#: Attribute of a :class:`Scene` holding its cached results, keyed by rounded inflation.
_CACHE_ATTR = "_shortest_paths"


def path_exists(scene: Scene, inflate: float) -> bool:
    """Whether the goal lies in the same part of the free region as the start.

    Args:
        scene: The scene.
        inflate: Body radius plus d_s, in metres.

    Returns:
        False also when the start or the goal itself is not collision-free.
    """
    return _component(scene, inflate) is not None


def shortest_path_length(scene: Scene, inflate: float) -> float:
    """Length in metres of the shortest collision-free path of the centre of a disk of
    radius ``inflate`` from ``scene.start`` to ``scene.goal``.

    Circles and the rounded corners of inflated obstacles are polygons
    (``world.QUAD_SEGS`` segments per quarter circle) whose chords lie at most
    ``inflate * (1 - cos(pi / (4 * QUAD_SEGS)))`` (0.4 mm for 0.35 m) inside the true
    arcs, so the length is exact to within about 1 mm. Cached on the scene per
    ``inflate``.

    Returns:
        The length; ``math.inf`` when there is no path; ``math.nan`` when the graph
        would have more than :data:`MAX_NODES` nodes (large benchmark scenes).
    """
    try:
        path = shortest_path(scene, inflate)
    except GraphTooLargeError:
        return math.nan
    if path is None:
        return math.inf
    return float(np.hypot(*np.diff(path, axis=0).T).sum())


def shortest_path(scene: Scene, inflate: float) -> np.ndarray | None:
    """The waypoints (k, 2) of the path :func:`shortest_path_length` measures, from start
    to goal, or None when there is none. Cached on the scene per ``inflate``.

    Raises:
        GraphTooLargeError: The visibility graph would exceed :data:`MAX_NODES` nodes.
    """
    cache = vars(scene).setdefault(_CACHE_ATTR, {})
    key = round(float(inflate), 9)
    if key not in cache:
        try:
            cache[key] = _solve(scene, key)
        except GraphTooLargeError as err:
            cache[key] = err
    path = cache[key]
    if isinstance(path, GraphTooLargeError):
        raise path
    return None if path is None else path.copy()


class GraphTooLargeError(ValueError):
    """The scene has too many obstacle vertices for the quadratic visibility test."""


def _component(scene: Scene, inflate: float) -> shapely.Polygon | None:
    """The part of the free region holding both start and goal, if there is one."""
    free = scene.field(inflate).free
    start = shapely.Point(scene.start[:2])
    goal = shapely.Point(scene.goal)
    for part in shapely.get_parts(free):
        if part.covers(start):
            return part if part.covers(goal) else None
    return None


def _reflex_vertices(region: shapely.Polygon) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Reflex vertices of ``region`` with their ring neighbours: (v, prev, next), each
    (n, 2).

    Only these can be bends of a shortest path; convex corners (the arena's, the inside
    of a U) never are.
    """
    region = orient(region, sign=1.0)  # the interior lies left of every ring
    verts, prevs, nexts = [], [], []
    for ring in [region.exterior, *region.interiors]:
        c = np.asarray(ring.coords)[:-1]
        if len(c) < 3:
            continue
        prev, nxt = np.roll(c, 1, axis=0), np.roll(c, -1, axis=0)
        a, b = c - prev, nxt - c
        right_turn = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0] < 0
        verts.append(c[right_turn])
        prevs.append(prev[right_turn])
        nexts.append(nxt[right_turn])
    if not verts:
        empty = np.zeros((0, 2))
        return empty, empty, empty
    return np.vstack(verts), np.vstack(prevs), np.vstack(nexts)


def _tangent(v: np.ndarray, prev: np.ndarray, nxt: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Whether the line through v along d keeps both ring neighbours on one side.

    A shortest path only leaves a reflex vertex along such a line (it wraps around the
    obstacle there), so other pairs need no segment test. Loose on purpose: an extra
    candidate costs one ``covers`` test, a missing one would lengthen the path.
    """
    c1 = d[..., 0] * (prev - v)[..., 1] - d[..., 1] * (prev - v)[..., 0]
    c2 = d[..., 0] * (nxt - v)[..., 1] - d[..., 1] * (nxt - v)[..., 0]
    tol = 1e-12 * (1.0 + np.einsum("...i,...i->...", d, d))
    return ((c1 >= -tol) & (c2 >= -tol)) | ((c1 <= tol) & (c2 <= tol))


def _solve(scene: Scene, inflate: float) -> np.ndarray | None:
    region = _component(scene, inflate)
    if region is None:
        return None
    start = np.asarray(scene.start[:2], dtype=float)
    goal = np.asarray(scene.goal, dtype=float)
    if np.array_equal(start, goal):
        return np.vstack([start, goal])
    v, prev, nxt = _reflex_vertices(region)
    if len(v) + 2 > MAX_NODES:
        raise GraphTooLargeError(
            f"scene {scene.name!r}: {len(v) + 2} visibility-graph nodes, more than "
            f"MAX_NODES = {MAX_NODES}"
        )
    nodes = np.vstack([start, goal, v])
    n = len(nodes)
    # Start and goal have no neighbours: give them their own position, which makes every
    # direction tangent there.
    prev = np.vstack([start, goal, prev])
    nxt = np.vstack([start, goal, nxt])
    slack = shapely.buffer(region, VISIBILITY_SLACK, quad_segs=1)
    shapely.prepare(slack)
    # Pairs in blocks of rows keep memory bounded by PAIR_BLOCK, whatever n is.
    rows = max(1, PAIR_BLOCK // n)
    edges_i, edges_j = [], []
    for lo in range(0, n, rows):
        i, j = np.nonzero(np.arange(lo, min(lo + rows, n))[:, None] < np.arange(n)[None, :])
        i += lo
        d = nodes[j] - nodes[i]
        keep = _tangent(nodes[i], prev[i], nxt[i], d) & _tangent(nodes[j], prev[j], nxt[j], d)
        keep &= np.einsum("ij,ij->i", d, d) > 0
        i, j = i[keep], j[keep]
        segs = shapely.linestrings(np.stack([nodes[i], nodes[j]], axis=1))
        visible = shapely.covers(slack, segs)
        edges_i.append(i[visible])
        edges_j.append(j[visible])
    i, j = np.concatenate(edges_i), np.concatenate(edges_j)
    w = np.hypot(*(nodes[j] - nodes[i]).T)
    graph = coo_matrix((w, (i, j)), shape=(n, n)).tocsr()
    dist, pred = dijkstra(graph, directed=False, indices=0, return_predecessors=True)
    if not math.isfinite(dist[1]):
        return None
    order = [1]
    while order[-1] != 0:
        order.append(int(pred[order[-1]]))
    return nodes[order[::-1]]
