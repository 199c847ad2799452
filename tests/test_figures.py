"""The scene as the figures draw it (hcnm_lab.figures.run.draw_scene): obstacles with their
holes open, and each mover's body where its track puts it at t = 0."""

import math

import matplotlib
import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle
from matplotlib.patches import Polygon as PolygonPatch
from scene_helpers import scene

from hcnm_lab.core.layout import scene_layout
from hcnm_lab.figures.run import body_patch, draw_scene, place_body

matplotlib.use("Agg")

RING = {"shape": "polygon", "vertices": [[2, 2], [8, 2], [8, 8], [2, 8]],
        "holes": [[[4, 4], [6, 4], [6, 6], [4, 6]]]}


def drawn(sc) -> tuple[Figure, object]:
    fig = Figure(figsize=(4, 4), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    draw_scene(ax, sc)
    fig.canvas.draw()
    return fig, ax


def pixel(fig, ax, x, y) -> np.ndarray:
    """The RGB drawn at data point (x, y)."""
    px, py = ax.transData.transform((x, y))
    img = np.asarray(fig.canvas.buffer_rgba())
    return img[int(round(img.shape[0] - py)), int(round(px)), :3]


@pytest.mark.parametrize("clockwise", [False, True])
def test_a_hole_is_drawn_open(clockwise):
    ring = dict(RING)
    if clockwise:  # either winding of shell and hole as written
        ring["vertices"] = ring["vertices"][::-1]
    fig, ax = drawn(scene(obstacles=[ring]))
    grey = np.full(3, round(0.55 * 255))
    assert np.abs(pixel(fig, ax, 3.0, 3.0).astype(int) - grey).max() <= 2  # the ring
    assert (pixel(fig, ax, 5.0, 5.0) == 255).all()  # the hole: the white background


def _movers():
    return scene(dynamic_obstacles=[
        # a disk starting at its start_point, half-way along the second segment
        {"path": [[1, 1], [3, 1], [3, 5]], "radius": 0.3, "start_point": [3.0, 3.0]},
        # a box turned with its heading, starting a quarter round its cycle: the cycle is
        # 4 m there and back, so 1 m along, at (6, 2), heading north
        {"path": [[6, 1], [6, 3]], "speed": 0.5, "phase": 0.25,
         "body": {"shape": "box", "size": [0.6, 0.2]}},
    ])


@pytest.mark.parametrize("as_layout", [False, True])
def test_movers_are_drawn_where_they_are_at_t0(as_layout):
    sc = _movers()
    fig, ax = drawn(scene_layout(sc) if as_layout else sc)
    (disk,) = [p for p in ax.patches if isinstance(p, Circle) and p.get_radius() == 0.3]
    assert disk.center == pytest.approx((3.0, 3.0))  # not the first waypoint (1, 1)
    (box,) = [p for p in ax.patches if isinstance(p, PolygonPatch)]
    xy = box.get_xy()
    # heading north: the 0.6 m side runs north-south, centred on (6, 2)
    assert xy.min(axis=0) == pytest.approx((5.9, 1.7)) and xy.max(axis=0) == pytest.approx(
        (6.1, 2.3))
    assert np.abs(pixel(fig, ax, 6.0, 2.25).astype(int) - pixel(fig, ax, 6.25, 2.0)).max() > 30


def test_the_layout_keeps_a_body_at_its_start_pose():
    layout = scene_layout(_movers())
    disk, box = layout.dynamic
    assert disk.start == pytest.approx((3.0, 3.0)) and disk.outline is None
    assert box.start == pytest.approx((6.0, 2.0))
    assert math.isclose(np.ptp(box.outline[:, 1]), 0.6) and math.isclose(
        np.ptp(box.outline[:, 0]), 0.2)


def test_a_body_patch_follows_its_mover():
    """What the round animation (hcnm_lab.render) does each frame: the body's outline at
    the mover's pose then, or the disk's centre."""
    sc = _movers()
    disk, box = sc.dynamic
    pos, heads = sc.dynamic_tracks(40, 0.1)
    patches = [body_patch(d.outline_at(*pos[0, j], heads[0, j]), pos[0, j], d.radius)
               for j, d in enumerate(sc.dynamic)]
    for j, (p, d) in enumerate(zip(patches, sc.dynamic, strict=True)):
        place_body(p, d.outline_at(*pos[40, j], heads[40, j]), pos[40, j])
    # 4 s later: the disk 0.8 m further north, at (3, 3.8); the box 1 m on to the far end
    # (6, 3) and 1 m back, at (6, 2) heading south; the patch is the body there
    assert patches[0].center == pytest.approx((3.0, 3.8))
    assert heads[40, 1] == pytest.approx(-math.pi / 2)
    np.testing.assert_allclose(patches[1].get_xy()[:4], box.outline_at(6.0, 2.0, -math.pi / 2),
                               atol=1e-12)
