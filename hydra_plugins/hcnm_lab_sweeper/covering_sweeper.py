"""The sweeper behind ``-m``: Hydra's basic sweeper, checking a covering set of configs.

Before it launches a batch, Hydra's ``BasicSweeper`` composes every job's config to fail
early, and then each launched job composes its config again: every config is composed
twice, and the first pass runs on one core before any job starts (about 0.2 s of CPU per
job here, a third of a short job's cost). :class:`CoveringSweeper` checks only a covering
subset of the batch: jobs chosen in order so that every swept override (``key=value``)
appears in at least one checked job, 20 of the paper sweep's 240. A value that fails on
its own is still caught before anything is launched; a failure that only a combination
of values shows is caught when that job composes its config, and fails that job.

It also hands the launcher :class:`hcnm_lab.config.compose_cache.ReusingConfigLoader`, which
composes a job's config once per config-group choice and applies the job's values to a
copy. The covering jobs are composed through it before launch, and the first of each
config-group choice by Hydra as well; a difference turns the reuse off for the sweep
(``hydra.sweeper.reuse_compose=false`` turns it off from the start).

Hydra loads sweepers only from its ``hydra_plugins`` namespace, so this lives there (it
registers ``hydra/sweeper=covering``, which ``conf/config.yaml`` selects).
"""

# No ``from __future__ import annotations``: Hydra imports plugin modules without
# registering them in sys.modules, and dataclasses then cannot resolve string annotations.
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

from hydra.core.config_store import ConfigStore
from hydra.types import HydraContext

from hcnm_lab.config.compose_cache import ReusingConfigLoader
from hcnm_lab.core.hydra_internals import basic_sweeper
from hcnm_lab.tracking.sweep import before_launch

# Hydra's, as its plugin scan left them (hcnm_lab.core.hydra_internals.basic_sweeper)
BasicSweeper, BasicSweeperConf = basic_sweeper()


def covering(batch: Sequence[Sequence[str]]) -> list[Sequence[str]]:
    """The jobs of ``batch``, in order, that bring an override no earlier one had."""
    seen: set[str] = set()
    out = []
    for job in batch:
        if not seen.issuperset(job):
            out.append(job)
            seen.update(job)
    return out


class CoveringSweeper(BasicSweeper):
    """:class:`BasicSweeper` that checks :func:`covering` of each batch before launch,
    with jobs composed once per config-group choice (``reuse_compose``)."""

    #: It calls :func:`hcnm_lab.tracking.sweep.before_launch` before each launch.
    calls_before_launch = True

    def __init__(self, max_batch_size: Any = None, params: Any = None,
                 reuse_compose: bool = True) -> None:
        super().__init__(max_batch_size=max_batch_size, params=params)
        self.reuse_compose = reuse_compose

    def setup(self, *, hydra_context: HydraContext, task_function: Any, config: Any) -> None:
        if self.reuse_compose:
            loader = ReusingConfigLoader.wrapping(hydra_context.config_loader)
            hydra_context = replace(hydra_context, config_loader=loader)
        super().setup(hydra_context=hydra_context, task_function=task_function, config=config)

    def validate_batch_is_legal(self, batch: Sequence[Sequence[str]]) -> None:
        checked = covering(batch)
        loader = self.hydra_context.config_loader
        if isinstance(loader, ReusingConfigLoader) and loader.enabled:
            loader.check_against_hydra(self.config, [list(j) for j in checked])
        else:
            super().validate_batch_is_legal(checked)
        # the sweep's parent run, made meanwhile by a helper process, before the launch
        before_launch()


@dataclass
class CoveringSweeperConf(BasicSweeperConf):
    _target_: str = "hydra_plugins.hcnm_lab_sweeper.covering_sweeper.CoveringSweeper"
    reuse_compose: bool = True


ConfigStore.instance().store(group="hydra/sweeper", name="covering",
                             node=CoveringSweeperConf, provider="hcnm_lab")
