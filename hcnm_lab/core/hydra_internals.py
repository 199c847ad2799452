"""Every part of Hydra's private API the project uses, in one place.

Hydra has no public hook to compose a sweep's jobs once per config-group choice
(:mod:`hcnm_lab.config.compose_cache`), to keep a worker's plugins from job to job, or to build
a sweeper on the basic one (``hydra_plugins/hcnm_lab_sweeper``), so those reach into
``hydra._internal`` and ``hydra.core.singleton``, which may change in any release. They
import what they use from here, nothing else imports Hydra's internals
(``tests/test_architecture.py``), and :func:`changes` names what a Hydra upgrade changed
of it: ``tests/test_hydra_internals.py`` fails on any, before a composition goes wrong.

Written for Hydra 1.3 (:data:`WRITTEN_FOR`; the version pinned in constraints.txt).
"""

from __future__ import annotations

import dataclasses
import inspect
from typing import Any

import hydra
from hydra._internal.config_loader_impl import ConfigLoaderImpl, get_overrides_dirname
from hydra._internal.core_plugins.basic_launcher import BasicLauncher
from hydra.core.singleton import Singleton

__all__ = ["BASIC_LAUNCHER", "ConfigLoaderImpl", "Singleton", "basic_sweeper",
           "get_overrides_dirname", "changes", "WRITTEN_FOR", "USED"]

#: The basic launcher's ``_target_`` (its jobs run one after another in the launching
#: process): what ``hydra/launcher=basic`` puts in ``hydra.launcher._target_``.
BASIC_LAUNCHER = f"{BasicLauncher.__module__}.{BasicLauncher.__qualname__}"

#: The Hydra release these were read from.
WRITTEN_FOR = "1.3.8"

#: What is used of each, with the parameters it is called or overridden with (in order).
USED: dict[str, tuple[str, ...]] = {
    "ConfigLoaderImpl.__init__": ("self", "config_search_path"),
    "ConfigLoaderImpl.load_configuration": ("self", "config_name", "overrides", "run_mode",
                                            "from_shell", "validate_sweep_overrides"),
    "ConfigLoaderImpl.load_sweep_config": ("self", "master_config", "sweep_overrides"),
    "ConfigLoaderImpl._apply_overrides_to_config": ("overrides", "cfg"),
    "ConfigLoaderImpl._parse_overrides_and_create_caching_repo": ("self", "config_name",
                                                                   "overrides"),
    "get_overrides_dirname": ("overrides", "exclude_keys", "item_sep", "kv_sep"),
    "BasicSweeper.__init__": ("self", "max_batch_size", "params"),
    "BasicSweeper.setup": ("self", "hydra_context", "task_function", "config"),
    "BasicSweeper.validate_batch_is_legal": ("self", "batch"),
    "BasicSweeper.split_arguments": ("overrides", "max_batch_size"),
    "Singleton.set_state": ("state",),
}


def basic_sweeper() -> tuple[type, type]:
    """Hydra's ``BasicSweeper`` and ``BasicSweeperConf`` as they are now. Asked for at
    the moment of use, never kept: Hydra's plugin scan executes every module of its core
    plugins again (``Plugins._scan_all_plugins`` runs ``exec_module`` on a module already
    imported), so a class kept from before the scan is no longer the one Hydra
    instantiates (a sweeper built on it failed in ``super().__init__``)."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper, BasicSweeperConf

    return BasicSweeper, BasicSweeperConf


def changes() -> list[str]:
    """What of :data:`USED` this Hydra does not have as written: a missing name, other
    parameters, ``Singleton._instances`` gone, other fields of ``BasicSweeperConf``.
    Empty when all is as the project was written for."""
    sweeper, sweeper_conf = basic_sweeper()
    found = {"ConfigLoaderImpl": ConfigLoaderImpl, "BasicSweeper": sweeper,
             "Singleton": Singleton, "get_overrides_dirname": get_overrides_dirname}
    out = []
    for name, params in USED.items():
        obj: Any = found.get(name.split(".")[0])
        for part in name.split(".")[1:]:
            obj = getattr(obj, part, None)
        if obj is None or not callable(obj):
            out.append(f"{name} is gone")
            continue
        got = tuple(inspect.signature(obj).parameters)
        if got != params:
            out.append(f"{name} takes {got}, not {params}")
    if not isinstance(getattr(Singleton, "_instances", None), dict):
        out.append("Singleton._instances is no longer a dict")
    fields = tuple(f.name for f in dataclasses.fields(sweeper_conf))
    if fields != ("_target_", "max_batch_size", "params"):
        out.append(f"BasicSweeperConf has the fields {fields}")
    return [f"Hydra {hydra.__version__} (written for {WRITTEN_FOR}): {c}" for c in out]
