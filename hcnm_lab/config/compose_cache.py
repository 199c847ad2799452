"""A sweep's job configs, composed once per choice of config groups; a command line's
config, composed once.

Hydra composes every job of a multirun from scratch (``ConfigLoaderImpl.
load_sweep_config``): it builds the defaults tree, loads and merges every config file,
then applies the job's ``key=value`` overrides. Jobs that differ only in values
(``seed=0..19``) share everything but the last step, and composing was about 40% of a
short job's CPU time here. :class:`ReusingConfigLoader` composes once per config-group
choice (the job's overrides that name a config group, and every ``hydra.*`` override)
and gives each job a copy with its value overrides applied the way Hydra applies them:
the same config, key for key, with the same ``hydra.overrides`` and
``hydra.job.override_dirname`` (``tests/test_compose_cache.py`` holds it to Hydra's own
composition). A job's copy is unpickled from its base's pickle. The cache lives in the
process: each launcher worker keeps its own, starting from the bases the launching
process composed, whose pickles travel with the loader.

:class:`hydra_plugins.hcnm_lab_sweeper.covering_sweeper.CoveringSweeper` installs it, and
composes every job it checks before launch through it (a bad value fails there, as it
would in Hydra) and the first of each config-group choice by Hydra as well: where the two
differ it falls back to Hydra's for the whole sweep, with a warning.

The command line itself is composed once (:func:`compose_once_per_command`, installed by
:func:`hcnm_lab.app.main`): ``hydra.main`` composes it to read ``hydra.mode`` and then again
for the run or the sweep; the second gets the first.

A launcher worker that receives the loader also keeps the Hydra plugins it found for its
first job (:func:`keep_plugins`): Hydra's launchers restore the parent's singletons before
every job and then look for every plugin again, about 19 ms a job here.
"""

from __future__ import annotations

import contextlib
import copy
import pickle
import warnings
from collections import Counter
from dataclasses import dataclass
from typing import Any

from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import Override
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf, open_dict

from hcnm_lab.core.hydra_internals import ConfigLoaderImpl, get_overrides_dirname
from hcnm_lab.core.memo import remembered

#: A base is pickled at most this many times before it is only deep-copied.
PICKLE_TRIES = 3


@dataclass
class _Base:
    """A composed config without value overrides, and its pickle: a job's copy is
    unpickled from it, in about a third of a deep copy's time (435 nodes: 2.8 ms for a
    pickle round trip against 8.4 ms, the same YAML)."""

    cfg: DictConfig
    blob: bytes | None = None
    tries: int = 0

    def copy(self) -> DictConfig:
        """A copy of the config, to apply a job's value overrides to."""
        if self.blob is None and self.tries < PICKLE_TRIES:
            self.tries += 1
            # In a launcher's worker, the first config it composes holds a class of
            # Hydra's launcher config that is no longer the one its module holds (Hydra
            # has imported its plugins again), and pickle refuses it: that base is
            # deep-copied; the bases the worker composes after it pickle.
            with contextlib.suppress(Exception):
                self.blob = pickle.dumps(self.cfg, pickle.HIGHEST_PROTOCOL)
        return copy.deepcopy(self.cfg) if self.blob is None else pickle.loads(self.blob)


#: (config name, group overrides) -> the composed config without value overrides.
_BASES: dict[tuple[Any, ...], _Base] = {}
#: (config name, hydra overrides) -> a repository that answers which keys are groups.
_REPOS: dict[tuple[Any, ...], Any] = {}
#: A base key -> Hydra's own composition of the one job of a sweep with that config-group
#: choice (:meth:`ReusingConfigLoader.check_against_hydra`): nothing to reuse, so that
#: job is composed once, by Hydra, not as a base and again by Hydra to check it.
_ALONE: dict[tuple[Any, ...], tuple[tuple[str, ...], _Base]] = {}


class ReusingConfigLoader(ConfigLoaderImpl):
    """Hydra's config loader, composing a sweep's jobs once per config-group choice."""

    def __init__(self, config_search_path: Any) -> None:
        super().__init__(config_search_path=config_search_path)
        #: False once a check found a difference: every job is then composed by Hydra
        #: (an attribute of the instance, so launcher workers receive it with it).
        self.enabled = True

    def __getstate__(self) -> dict[str, Any]:
        # sent to a launcher's worker: with the pickles of the bases composed here (the
        # covering sweeper's check composes some before launch), so that it need not
        # compose them again (about 140 ms each)
        return {**self.__dict__,
                "_shipped": {key: base.blob for key, base in _BASES.items()
                             if base.blob is not None},
                "_alone": {key: (job, blob) for key, (job, base) in _ALONE.items()
                           if (blob := _pickled(base.cfg)) is not None}}

    def __setstate__(self, state: dict[str, Any]) -> None:
        # unpickled: this process is a launcher's worker, about to run the sweep's jobs
        shipped = state.pop("_shipped", {})
        alone = state.pop("_alone", {})
        self.__dict__.update(state)
        for key, blob in shipped.items():
            if key not in _BASES:
                _BASES[key] = _Base(pickle.loads(blob), blob)
        for key, (job, blob) in alone.items():
            _ALONE[key] = (job, _Base(pickle.loads(blob), blob))
        keep_plugins()

    @classmethod
    def wrapping(cls, loader: ConfigLoaderImpl) -> ReusingConfigLoader:
        """A reusing loader with ``loader``'s search path."""
        return cls(config_search_path=loader.config_search_path)

    def load_sweep_config(self, master_config: DictConfig,
                          sweep_overrides: list[str]) -> DictConfig:
        if not self.enabled:
            return super().load_sweep_config(master_config, sweep_overrides)
        return self._compose(master_config, sweep_overrides)[1]

    def _compose(self, master_config: DictConfig, sweep_overrides: list[str]
                 ) -> tuple[tuple[Any, ...], DictConfig]:
        """The job's base key and its config, from the base composed for its groups."""
        key, base_lines, values, app, hydra = self._split(master_config, sweep_overrides)
        job_lines, alone = _ALONE.pop(key, ((), None))
        if alone is not None and job_lines == tuple(sweep_overrides):
            # Hydra's composition of this job: only the sweep's environment lines came
            # since (added to the master after the check)
            cfg = alone.copy()
            ConfigLoaderImpl._apply_overrides_to_config(_env_lines(master_config), cfg)
            with open_dict(cfg.hydra):
                cfg.hydra.overrides.hydra = hydra
            OmegaConf.copy_cache(from_config=master_config, to_config=cfg)
            return key, cfg
        cfg = remembered(_BASES, key, lambda: _Base(self.load_configuration(
            config_name=key[0], overrides=base_lines, run_mode=RunMode.RUN))).copy()
        ConfigLoaderImpl._apply_overrides_to_config(values, cfg)
        job = cfg.hydra.job
        with open_dict(cfg.hydra):
            cfg.hydra.overrides.hydra = hydra
            cfg.hydra.overrides.task = [o.input_line for o in app]
            job.override_dirname = get_overrides_dirname(
                overrides=app, kv_sep=job.config.override_dirname.kv_sep,
                item_sep=job.config.override_dirname.item_sep,
                exclude_keys=job.config.override_dirname.exclude_keys)
        OmegaConf.copy_cache(from_config=master_config, to_config=cfg)
        return key, cfg

    def _split(self, master_config: DictConfig, sweep_overrides: list[str]
               ) -> tuple[tuple[Any, ...], list[str], list[Override], list[Override],
                          list[str]]:
        """The job's base key (config name, every group choice and hydra override but
        the environment's), the lines its base is composed with, its value overrides
        (the environment's first), its app overrides and every hydra override line.

        A hydra override of ``hydra.job.env_set`` sets a value that composing does not
        read: it is applied to each job's copy as a value, in Hydra's order (the
        master's, then the job's with its other values), not composed into its base. The sweep
        callback adds such lines after the covering sweeper's check has composed the
        bases a launcher's workers then receive."""
        name = master_config.hydra.job.config_name
        hydra_lines = list(OmegaConf.to_container(master_config.hydra.overrides.hydra))
        parser = OverridesParser.create()
        env, base_hydra = _env_and_base(parser.parse_overrides(hydra_lines))
        parsed = parser.parse_overrides(list(sweep_overrides))
        own, values = _composed_and_valued(self._repo(name, base_hydra), parsed)
        app = [o for o in parsed if not o.is_hydra_override()]
        hydra = hydra_lines + [o.input_line for o in parsed if o.is_hydra_override()]
        key = (name, (*base_hydra, *own))
        return key, base_hydra + own, env + values, app, hydra

    def _repo(self, name: Any, hydra_lines: list[str]) -> Any:
        """The repository Hydra would compose with (search path as the primary config
        and the hydra overrides set it), made once per process."""
        def make() -> Any:
            return self._parse_overrides_and_create_caching_repo(name, hydra_lines)[1]

        return remembered(_REPOS, (name, tuple(hydra_lines)), make)

    def check_against_hydra(self, master_config: DictConfig,
                            jobs: list[list[str]]) -> bool:
        """Compose ``jobs`` (a value that fails fails here, as in Hydra), and the first
        job of each config-group choice both ways as well; on a difference warn, turn
        reuse off and return False."""
        _ALONE.clear()  # none of an earlier sweep's
        keys = [self._split(master_config, list(job))[0] for job in jobs]
        shared = {key for key, n in Counter(keys).items() if n > 1}
        checked: set[tuple[Any, ...]] = set()
        for key, job in zip(keys, jobs, strict=True):
            if key not in shared:  # the only job of its choice: Hydra's, kept for it
                _ALONE[key] = (tuple(job), _Base(super().load_sweep_config(master_config,
                                                                           list(job))))
                continue
            key, mine = self._compose(master_config, list(job))
            if key in checked:
                continue
            checked.add(key)
            hydras = super().load_sweep_config(master_config, list(job))
            if _comparable(mine) != _comparable(hydras):
                warnings.warn(f"composing job {' '.join(job)} once per config-group choice "
                              "differs from Hydra's composition; every job is composed by "
                              "Hydra in this sweep", stacklevel=2)
                self.enabled = False
                return False
        return True


def _env_lines(master_config: DictConfig) -> list[Override]:
    """The master's hydra overrides that only set a job's environment variable."""
    lines = list(OmegaConf.to_container(master_config.hydra.overrides.hydra))
    return [o for o in OverridesParser.create().parse_overrides(lines) if _sets_env(o)]


def _pickled(cfg: DictConfig) -> bytes | None:
    """``cfg``'s pickle, or None where pickle refuses it (see :meth:`_Base.copy`)."""
    try:
        return pickle.dumps(cfg, pickle.HIGHEST_PROTOCOL)
    except Exception:
        return None


def _env_and_base(master: list[Override]) -> tuple[list[Override], list[str]]:
    """The master's hydra overrides that set ``hydra.job.env_set`` (applied as values),
    and the lines of the others (composed into the base)."""
    return ([o for o in master if _sets_env(o)],
            [o.input_line for o in master if not _sets_env(o)])


def _composed_and_valued(repo: Any, parsed: list[Override]) -> tuple[list[str], list[Override]]:
    """A job's override lines its base is composed with (group choices and hydra
    overrides but ``env_set``), and the value overrides applied to its copy, in order."""
    grouped = [(o.is_hydra_override() and not _sets_env(o)) or _is_group(repo, o)
               for o in parsed]
    return ([o.input_line for o, g in zip(parsed, grouped, strict=True) if g],
            [o for o, g in zip(parsed, grouped, strict=True) if not g])


def _sets_env(o: Override) -> bool:
    """Whether ``o`` only sets a job's environment variable (``hydra.job.env_set``)."""
    return (o.key_or_group.startswith("hydra.job.env_set.") and not o.is_delete()
            and not o.is_sweep_override())


def _is_group(repo: Any, o: Override) -> bool:
    """Whether Hydra reads ``o`` as a config-group choice (its ``Overrides`` rule: the
    key names a group and the value is not a dict)."""
    return repo.group_exists(o.key_or_group) and not isinstance(o.value(), dict)


def _comparable(cfg: DictConfig) -> str:
    """The config as YAML, unresolved, without the process's working directory."""
    c = copy.deepcopy(cfg)
    with open_dict(c.hydra):
        c.hydra.runtime.cwd = ""
    return OmegaConf.to_yaml(c)


def keep_plugins() -> None:
    """Make Hydra keep this process's plugins from job to job.

    Before every job a launcher's worker calls ``Singleton.set_state`` with the parent's
    singletons, which leave the plugins out (they do not pickle), and that finds every
    plugin again (``Plugins.instance()``: ~19 ms). The plugins installed do not change
    while a worker runs, so the ones it found first are put back into each job's state
    instead. Idempotent; the wrapped method is Hydra's, unchanged in every other way."""
    from hydra.core.plugins import Plugins

    from hcnm_lab.core.hydra_internals import Singleton

    hydras = Singleton.set_state
    if getattr(hydras, "keeps_plugins", False):
        return

    def set_state(state: Any) -> None:
        mine = Singleton._instances.get(Plugins)
        if mine is not None and Plugins not in state["instances"]:
            state = {**state, "instances": {**state["instances"], Plugins: mine}}
        hydras(state)

    set_state.keeps_plugins = True  # type: ignore[attr-defined]
    Singleton.set_state = staticmethod(set_state)  # type: ignore[method-assign]


#: The composition ``Hydra.get_mode`` made, kept for the one that follows it.
_MODE: list[tuple[tuple[Any, ...], DictConfig]] = []


def compose_once_per_command() -> None:
    """Make Hydra compose a command line's config once, not twice.

    ``hydra.main`` composes the config first only to read ``hydra.mode``
    (``Hydra.get_mode``: the one composition that does not check sweep overrides), then
    again, from scratch, for the run or the sweep, with the same overrides and
    ``hydra.mode=RUN`` (or ``MULTIRUN``) appended when the config sets no mode: about
    0.85 s of every command's start here. This keeps the first composition and hands it
    to the second, after the second's own check of the overrides (a sweep override
    without ``--multirun`` still fails as in Hydra), with the appended ``hydra.mode``
    applied and recorded as Hydra records a hydra override. A run refuses a missing
    config-group choice that ``get_mode`` skips: a config that has one is composed
    again. ``tests/test_compose_cache.py`` holds the result to Hydra's own composition.
    Idempotent; the wrapped method is Hydra's, unchanged in every other call."""
    hydras = ConfigLoaderImpl.load_configuration
    if getattr(hydras, "once_per_command", False):
        return

    def load_configuration(self: ConfigLoaderImpl, config_name: Any, overrides: list[str],
                           run_mode: RunMode, from_shell: bool = True,
                           validate_sweep_overrides: bool = True) -> DictConfig:
        kept = _MODE.pop() if _MODE else None
        cfg = _reused(self, kept, config_name, list(overrides), run_mode, from_shell) \
            if validate_sweep_overrides else None
        if cfg is not None:
            return cfg
        cfg = hydras(self, config_name, overrides, run_mode, from_shell=from_shell,
                     validate_sweep_overrides=validate_sweep_overrides)
        if not validate_sweep_overrides:  # Hydra.get_mode: it only reads hydra.mode
            _MODE[:] = [((config_name, tuple(overrides)), cfg)]
        return cfg

    load_configuration.once_per_command = True  # type: ignore[attr-defined]
    ConfigLoaderImpl.load_configuration = load_configuration  # type: ignore[method-assign]


def _reused(loader: ConfigLoaderImpl, kept: Any, config_name: Any, overrides: list[str],
            run_mode: RunMode, from_shell: bool) -> DictConfig | None:
    """``kept`` (get_mode's key and composition) for this composition, or None."""
    if kept is None:
        return None
    (name, first), cfg = kept
    extra = overrides[len(first):]
    if name != config_name or tuple(overrides[:len(first)]) != first or \
            extra not in ([], ["hydra.mode=RUN"], ["hydra.mode=MULTIRUN"]):
        return None
    choices = cfg.hydra.runtime.choices
    if run_mode == RunMode.RUN and any(OmegaConf.is_missing(choices, k) for k in choices):
        return None  # a missing choice get_mode skipped: the run's composition refuses it
    parser = OverridesParser.create()
    loader.validate_sweep_overrides_legal(overrides=parser.parse_overrides(overrides),
                                          run_mode=run_mode, from_shell=from_shell)
    added = parser.parse_overrides(extra)
    ConfigLoaderImpl._apply_overrides_to_config(added, cfg)
    for o in added:
        cfg.hydra.overrides.hydra.append(o.input_line)
    return cfg


#: (where, config-group overrides) -> :func:`compose_reusing`'s composed base.
_APP_BASES: dict[tuple[Any, ...], _Base] = {}


def compose_reusing(compose: Any, overrides: list[str], where: Any = None) -> DictConfig:
    """``compose(lines)`` (Hydra's ``compose`` API) for ``overrides``, composed once per
    config-group choice in this process: the overrides
    that name a config group (and every ``hydra.*`` or deleting override) compose a base,
    kept; a copy of it takes the value overrides the way Hydra applies them after
    composing. The phases of ``+experiment=transfer`` or ``readings`` compose twice a
    job (about 0.3 s each here), and the benchmark and tuner compose every run.
    ``where`` tells apart bases of different search paths or callers. Where ``compose``
    returns the hydra block, its record of the overrides (``hydra.overrides.task``) is the
    base's: :func:`hcnm_lab.config.composition.compose` drops the block, a job's phases never ask for
    it. ``tests/test_compose_cache.py`` holds both to Hydra's composition."""
    from hydra.core.global_hydra import GlobalHydra

    parser = OverridesParser.create()
    parsed = parser.parse_overrides(list(overrides))
    loader = GlobalHydra.instance().config_loader()
    repo = remembered(_REPOS, ("config", (), where), lambda: (
        loader._parse_overrides_and_create_caching_repo("config", [])[1]))
    grouped = [o.is_hydra_override() or o.is_delete() or _is_group(repo, o) for o in parsed]
    base = [o for o, g in zip(parsed, grouped, strict=True) if g]
    values = [o for o, g in zip(parsed, grouped, strict=True) if not g]
    key = (where, tuple(o.input_line for o in base))
    cfg = remembered(_APP_BASES, key, lambda: _Base(compose(list(key[1])))).copy()
    ConfigLoaderImpl._apply_overrides_to_config(values, cfg)
    return cfg
