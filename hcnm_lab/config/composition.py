"""The app's config, composed: the config folder, and :func:`compose`, the one way library
code (benchmarks, the tuner, the Gymnasium door, plugins, notebooks, tests) composes it
outside a Hydra job. The Hydra app (:mod:`hcnm_lab.app`) composes through ``hydra.main``;
both compose once per config-group choice in a process (:mod:`hcnm_lab.config.compose_cache`,
where Hydra's internals are touched) and resolve a scene file the same way
(:func:`hcnm_lab.config.scene_file.resolve`).
"""

from __future__ import annotations

import functools
import os
from collections.abc import Sequence
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

CONF_DIR = str(Path(__file__).resolve().parents[2] / "conf")

# Output folders (conf/config.yaml) end in the launching process's id: runs started in
# the same second never share one. Cached like Hydra's ${now:}, so a sweep's workers see
# the launching process's value.
if not OmegaConf.has_resolver("hcnm_lab.pid"):
    OmegaConf.register_new_resolver("hcnm_lab.pid", os.getpid, use_cache=True)


@functools.cache
def app_defaults() -> DictConfig:
    """conf/config.yaml as written (its own keys, no group composed): where the defaults
    of the top-level and ``sim`` keys are written, once, for whatever needs one without
    composing (a report reading runs that did not log a key)."""
    return OmegaConf.load(Path(CONF_DIR) / "config.yaml")


def compose(overrides: Sequence[str] = ()) -> DictConfig:
    """The app's config composed with ``overrides``, plugins loaded, without starting a
    Hydra job (no output folder): for benchmarks, notebooks, tests and the Gymnasium
    environment. Inside a running Hydra app, that app's config loader is used. A scene
    file can be given by path: ``env=path/to/scene.yaml`` or ``env.file=...``
    (:mod:`hcnm_lab.config.scene_file`)."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from hcnm_lab.config.compose_cache import compose_reusing
    from hcnm_lab.config.plugins import load_plugins
    from hcnm_lab.config.scene_file import path_overrides, resolve
    from hcnm_lab.core.files import bound_omegaconf_loads

    bound_omegaconf_loads()  # the config group files read within bounds, like any file
    load_plugins()
    overrides = path_overrides(overrides)  # env=path/to/scene.yaml -> env.file=...

    def lines(ovs: list[str]) -> DictConfig:
        return hydra_compose("config", overrides=ovs, return_hydra_config=True)

    # composed once per config-group choice in this process (compose_cache.py)
    if GlobalHydra.instance().is_initialized():
        cfg = compose_reusing(lines, overrides, where="app")
    else:
        with initialize_config_dir(CONF_DIR, version_base="1.3"):
            cfg = compose_reusing(lines, overrides, where=CONF_DIR)
    return resolve(cfg, overrides)  # env.file read, env.name checked; hydra block dropped
