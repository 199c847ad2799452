"""A ready run outside a Hydra job: compose the config (tracking off), validate it,
build the world. Benchmarks, the Gymnasium environment, plugins and tests start here;
the Hydra app (:func:`hcnm_lab.app.run`) does the same from its own composed config.
"""

from __future__ import annotations

from collections.abc import Sequence

from omegaconf import DictConfig

from hcnm_lab.app import compose
from hcnm_lab.build import build_world
from hcnm_lab.config import Settings, settings_from
from hcnm_lab.runner import World


def assemble(overrides: Sequence[str] = (), *, cfg: DictConfig | dict | None = None,
             record: bool = True, path_ratio: bool = True) -> tuple[Settings, World]:
    """Settings and world for ``overrides`` composed with ``tracking=none`` (or for a
    ``cfg`` composed elsewhere, as given).

    Args:
        overrides: Hydra overrides, e.g. ``["env=static", "learner=hrlm", "seed=3"]``.
        cfg: A config to use instead of composing one (``overrides`` must be empty).
        record: Record trajectories (:class:`hcnm_lab.engine.sim.Engine`).
        path_ratio: Compute the shortest path, for ``round/path_ratio``.

    Raises:
        ConfigError: The config is invalid (one line naming the key).
    """
    if cfg is None:
        cfg = compose(["tracking=none", *overrides])
    elif overrides:
        raise ValueError("assemble: give overrides or cfg, not both")
    s = settings_from(cfg)
    return s, build_world(s, record=record, path_ratio=path_ratio)
