"""The scene as the figures draw it (hcnm_lab.figures.draw_scene): obstacles with their
holes open."""

import matplotlib
import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from scene_helpers import scene

from hcnm_lab.figures import draw_scene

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
