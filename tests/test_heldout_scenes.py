"""The held-out scenes (conf/env/heldout_*.yaml): listed, and the mirrored ones are exact
mirrors of the paper's scenes. (That each one loads, validates and has a path is
tests/test_scenes.py's, which covers every file in conf/env.)"""

import math
from pathlib import Path

import pytest
import shapely
from omegaconf import OmegaConf
from shapely import affinity

from hcnm_lab.core.schema import EnvCfg
from hcnm_lab.engine.scenarios import HELDOUT_SCENES, build_scene

ENV_DIR = Path(__file__).resolve().parents[1] / "conf" / "env"


def load_env(name: str) -> EnvCfg:
    return OmegaConf.to_object(
        OmegaConf.merge(OmegaConf.structured(EnvCfg), OmegaConf.load(ENV_DIR / f"{name}.yaml"))
    )


def test_the_list_is_every_heldout_file():
    assert set(HELDOUT_SCENES) == {p.stem for p in ENV_DIR.glob("heldout_*.yaml")}
    assert len(HELDOUT_SCENES) >= 8


@pytest.mark.parametrize("paper", ["static", "dynamic", "mixed", "utrap"])
def test_mirror_is_the_paper_scene_mirrored(paper):
    a, b = build_scene(load_env(paper)), build_scene(load_env(f"heldout_{paper}_mirror"))
    w = a.width

    def flip(g):
        return affinity.scale(g, -1.0, 1.0, origin=(w / 2, 0.0))

    assert (b.width, b.height) == (a.width, a.height)
    assert b.goal == pytest.approx((w - a.goal[0], a.goal[1]))
    assert b.start[:2] == pytest.approx((w - a.start[0], a.start[1]))
    assert math.cos(b.start[2]) == pytest.approx(-math.cos(a.start[2]))
    assert math.sin(b.start[2]) == pytest.approx(math.sin(a.start[2]))
    for pa, pb in zip(a.obstacles, b.obstacles, strict=True):
        assert shapely.symmetric_difference(flip(pa), pb).area < 1e-9
    for da, db in zip(a.dynamic, b.dynamic, strict=True):
        assert db.waypoints[:, 0] == pytest.approx(w - da.waypoints[:, 0])
        assert db.waypoints[:, 1] == pytest.approx(da.waypoints[:, 1])
        assert (db.radius, db.speed, db.mode) == (da.radius, da.speed, da.mode)


def test_swap_exchanges_start_and_goal():
    a, b = build_scene(load_env("mixed")), build_scene(load_env("heldout_mixed_swap"))
    assert b.start[:2] == a.goal and b.goal == a.start[:2]
    assert all(p.equals(q) for p, q in zip(a.obstacles, b.obstacles, strict=True))
