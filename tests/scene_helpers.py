"""Tiny scenes for the engine and sensing tests."""

from omegaconf import OmegaConf

from hcnm_lab.core.schema import EnvCfg
from hcnm_lab.engine.scenarios import build_scene


def env_cfg(**kw) -> EnvCfg:
    """An EnvCfg from keyword data (10 x 10 arena by default)."""
    base = {"name": "t", "arena": [10, 10], "start": {"x": 1, "y": 1, "heading_deg": 0},
            "goal": {"x": 9, "y": 9}}
    base.update(kw)
    return OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(EnvCfg), base))


def scene(**kw):
    """A Scene from keyword data; walls are not obstacles unless ``walls=True``."""
    walls = kw.pop("walls", False)
    return build_scene(env_cfg(**kw), walls_are_obstacles=walls)
