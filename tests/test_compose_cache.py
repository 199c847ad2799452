"""A sweep's jobs composed once per config-group choice (hcnm_lab/config/compose_cache.py) give
Hydra's own configs, key for key; a difference turns the reuse off."""

from __future__ import annotations

import copy
import itertools
import pickle
from pathlib import Path

import pytest
from hydra import initialize_config_dir
from hydra._internal.config_loader_impl import ConfigLoaderImpl
from hydra.core.global_hydra import GlobalHydra
from hydra.errors import ConfigCompositionException, MissingConfigException
from hydra.types import RunMode
from omegaconf import DictConfig, ListConfig, open_dict, read_write
from omegaconf.errors import ConfigAttributeError

from hcnm_lab.config import compose_cache
from hcnm_lab.config.compose_cache import ReusingConfigLoader, _comparable

#: Every test here starts processes (runs, sweeps, servers, a browser) or reads many
#: runs back: the full suite only, not the fast tier (-m "not slow").
pytestmark = pytest.mark.slow

CONF = Path(__file__).resolve().parent.parent / "conf"
# The sweep's own overrides (its master config's hydra.overrides.hydra among them).
MASTER = ["hydra.sweep.dir=/tmp/x", "hydra.job.chdir=true", "tracking=none"]
JOBS = [
    *([f"learner={le}", f"env={e}", "seed=0"]
      for le, e in itertools.product(("hcnm", "cnm", "hrlm"), ("static", "utrap"))),
    ["learner=cnm", "env=utrap", "seed=7"],                   # the groups of a job before
    ["learner=hcnm", "learner.kb_t0=2.5", "seed=3"],          # a value inside a group
    ["seed=4", "learner=hrlm", "learner.alpha=0.3"],          # values before the group
    ["+experiment=transfer", "seed=1"],                       # an appended group
    ["+experiment=paper", "env=mixed", "seed=2"],
    ["env=heldout_clutter", "max_rounds=3", "env.goal_tolerance=0.3"],
    ["subtasks=paper_binary", "+extra_key=5", "learner=cnm"],  # a new key, force-added
    ["robot=fish", "env=fishpond", "seed=0"],                 # a plugin's groups
    ["learner=hcnm", "hydra.job.name=other", "seed=9"],       # a hydra override per job
    ["++hydra.job.env_set.HCNM_X=a b", "env=utrap", "seed=2"],  # a job's own environment
]


@pytest.fixture(scope="module")
def loaders():
    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        hydra_loader = GlobalHydra.instance().config_loader()
        master = hydra_loader.load_configuration("config", MASTER, RunMode.MULTIRUN)
        yield master, hydra_loader, ReusingConfigLoader.wrapping(hydra_loader)


@pytest.mark.parametrize("job", JOBS, ids=[" ".join(j) for j in JOBS])
def test_a_reused_composition_is_hydras(loaders, job):
    master, hydra_loader, mine = loaders
    ours = mine.load_sweep_config(master, list(job))
    theirs = hydra_loader.load_sweep_config(master, list(job))
    assert _comparable(ours) == _comparable(theirs)
    assert list(ours.hydra.overrides.task) == [o for o in job
                                              if not o.lstrip("+~").startswith("hydra.")]
    # ... and the next job of the same groups starts from a copy, not from this one
    again = mine.load_sweep_config(master, list(job))
    assert _comparable(again) == _comparable(theirs)
    # copies made from the base's pickle, with Hydra's flags node for node (struct
    # mode: a new key is refused)
    assert all(b.blob is not None for b in compose_cache._BASES.values())
    assert _flags(ours) == _flags(again) == _flags(theirs)
    for cfg in (ours, again, theirs):
        with pytest.raises(ConfigAttributeError):
            cfg.no_such_key = 1


def _flags(node, path="") -> list[tuple[str, dict]]:
    """Every node's path and its own OmegaConf flags (struct, readonly, ...)."""
    out = [(path, dict(node._metadata.flags))]
    if isinstance(node, DictConfig | ListConfig):
        keys = range(len(node)) if isinstance(node, ListConfig) else node.keys()
        for k in keys:
            out += _flags(node._get_node(k), f"{path}.{k}")
    return out


def test_jobs_of_one_group_choice_compose_once(loaders):
    master, _, mine = loaders
    compose_cache._BASES.clear()
    for s in range(5):
        cfg = mine.load_sweep_config(master, ["learner=hrlm", "env=dynamic", f"seed={s}"])
        assert cfg.seed == s
    assert len(compose_cache._BASES) == 1


def test_a_base_that_does_not_pickle_is_deep_copied(loaders, monkeypatch):
    """A base that pickle refuses (as in a launcher worker's first job) is copied by
    ``copy.deepcopy``: the same config; pickling is tried again a few times, then no
    more."""
    master, hydra_loader, _ = loaders
    cfg = hydra_loader.load_sweep_config(master, ["learner=cnm", "env=utrap"])
    base = compose_cache._Base(cfg)
    calls = []

    def refuse(obj, protocol=None):
        calls.append(obj)
        raise pickle.PicklingError("Can't pickle <class 'X'>: it's not the same object as X")

    monkeypatch.setattr(compose_cache.pickle, "dumps", refuse)
    copies = [base.copy() for _ in range(compose_cache.PICKLE_TRIES + 2)]
    assert len(calls) == compose_cache.PICKLE_TRIES and base.blob is None
    assert all(_comparable(c) == _comparable(cfg) and c is not cfg for c in copies)
    copies[0].seed = 99  # each job's own
    assert cfg.seed != 99 and copies[1].seed != 99


@pytest.mark.parametrize(("job", "error"), [
    (["env=no_such_scene"], MissingConfigException),
    (["no_such_key=1"], ConfigCompositionException),
])
def test_bad_jobs_fail_as_hydra_fails(loaders, job, error):
    master, hydra_loader, mine = loaders
    with pytest.raises(error) as theirs:
        hydra_loader.load_sweep_config(master, job)
    with pytest.raises(error) as ours:
        mine.load_sweep_config(master, job)
    assert str(ours.value) == str(theirs.value)


def test_a_difference_from_hydra_turns_the_reuse_off(loaders):
    master, hydra_loader, _ = loaders
    mine = ReusingConfigLoader.wrapping(hydra_loader)
    job, other = ["learner=hcnm", "env=static", "seed=0"], ["learner=hcnm", "env=static", "seed=1"]
    assert mine.check_against_hydra(master, [job, other]) and mine.enabled
    [key] = [k for k in compose_cache._BASES if "env=static" in k[1] and "learner=hcnm" in k[1]]
    base = compose_cache._BASES[key]
    try:
        compose_cache._BASES[key] = compose_cache._Base(
            hydra_loader.load_sweep_config(master, ["env=utrap"]))
        with pytest.warns(UserWarning, match="composed by Hydra in this sweep"):
            assert not mine.check_against_hydra(master, [job, other])
        assert not mine.enabled
        cfg = mine.load_sweep_config(master, job)  # now Hydra's composition
        assert cfg.env.name == "static"
    finally:
        compose_cache._BASES[key] = base


def test_the_only_job_of_its_groups_is_composed_once_by_hydra(loaders, monkeypatch):
    """Nothing to reuse: the check keeps Hydra's composition for the launch, which adds
    the sweep's environment lines to it (they come after the check), as Hydra would."""
    master, hydra_loader, _ = loaders
    mine = ReusingConfigLoader.wrapping(hydra_loader)
    alone, pair = ["learner=cnm", "env=utrap", "seed=5"], (["seed=1"], ["seed=2"])
    calls: list[list[str]] = []
    hydras = ConfigLoaderImpl.load_configuration

    def counted(self, config_name, overrides, run_mode, **kw):
        calls.append(list(overrides))
        return hydras(self, config_name, overrides, run_mode, **kw)

    monkeypatch.setattr(ConfigLoaderImpl, "load_configuration", counted)
    assert mine.check_against_hydra(master, [alone, *pair])
    assert sum("learner=cnm" in c for c in calls) == 1  # once, not as a base and again
    launched = copy.deepcopy(master)
    with open_dict(launched.hydra):
        launched.hydra.overrides.hydra.append("++hydra.job.env_set.HCNM_SWEEP_ID=s1")
    ours = mine.load_sweep_config(launched, list(alone))
    assert sum("learner=cnm" in c for c in calls) == 1  # the kept one, not composed again
    theirs = hydra_loader.load_sweep_config(launched, list(alone))
    assert ours.hydra.job.env_set.HCNM_SWEEP_ID == "s1"
    assert _comparable(ours) == _comparable(theirs)
    again = mine.load_sweep_config(launched, list(alone))  # used once: now from a base
    assert _comparable(again) == _comparable(theirs)


def test_the_check_composes_every_job_so_a_bad_value_fails_before_launch(loaders):
    master, hydra_loader, _ = loaders
    mine = ReusingConfigLoader.wrapping(hydra_loader)
    good, bad = ["learner=hcnm", "seed=0"], ["learner=hcnm", "learner.no_such_key=1"]
    with pytest.raises(ConfigCompositionException, match="no_such_key"):
        mine.check_against_hydra(master, [good, bad])  # the same groups as a good job



def _with_the_sweeps_environment(master):
    """``master`` with the hydra overrides the sweep callback adds after the check (the
    jobs' environment: ``hydra.job.env_set``), made by the callback's own quoting."""
    from hcnm_lab.tracking.sweep import ENV_PARENT_RUN, ENV_SWEEP_ID, ENV_URI, _quote

    later = copy.deepcopy(master)
    env = {ENV_SWEEP_ID: "20261217-040414-e2ec50", ENV_URI: "sqlite:////tmp/x/m.db",
           ENV_PARENT_RUN: "0123456789abcdef0123456789abcdef"}
    with read_write(later.hydra), open_dict(later.hydra):
        later.hydra.overrides.hydra = [*later.hydra.overrides.hydra,
                                       *(f"++hydra.job.env_set.{k}={_quote(v)}"
                                         for k, v in env.items())]
    return later, env


def test_the_environment_set_after_the_check_is_a_value_of_each_job(loaders):
    """The sweep's environment, added to the master's hydra overrides after the bases
    were composed, is applied to each job's copy as Hydra applies it: no new base, and
    Hydra's config (its env_set and its list of hydra overrides among it)."""
    master, hydra_loader, mine = loaders
    job = ["learner=cnm", "env=dynamic", "seed=2"]
    mine.load_sweep_config(master, job)  # as the check composes it, before the lines
    bases = len(compose_cache._BASES)
    later, env = _with_the_sweeps_environment(master)
    ours = mine.load_sweep_config(later, ["learner=cnm", "env=dynamic", "seed=3"])
    theirs = hydra_loader.load_sweep_config(later, ["learner=cnm", "env=dynamic", "seed=3"])
    assert len(compose_cache._BASES) == bases
    assert _comparable(ours) == _comparable(theirs) and _flags(ours) == _flags(theirs)
    assert dict(ours.hydra.job.env_set) == env
    assert list(ours.hydra.overrides.hydra) == list(theirs.hydra.overrides.hydra)


def test_a_worker_receives_the_bases_composed_before_launch(loaders, monkeypatch):
    """The loader a launcher sends carries the pickles of the bases composed in the
    launching process: a worker that receives it (with the sweep's environment added
    to the master's overrides since) composes none of them again, and its jobs'
    configs are Hydra's."""
    from hydra._internal.config_loader_impl import ConfigLoaderImpl
    from hydra.core.singleton import Singleton

    master, hydra_loader, mine = loaders
    job = ["learner=hrlm", "env=mixed", "seed=6"]
    mine.load_sweep_config(master, ["learner=hrlm", "env=mixed", "seed=5"])  # the check's
    later, _ = _with_the_sweeps_environment(master)
    theirs = hydra_loader.load_sweep_config(later, job)
    sent = pickle.dumps(mine)  # by the parent, as a launcher sends it
    kept, hydras = dict(compose_cache._BASES), Singleton.__dict__["set_state"]
    compose_cache._BASES.clear()  # a worker's process: nothing composed yet
    try:
        worker = pickle.loads(sent)
        assert set(compose_cache._BASES) == set(kept)

        def compose(*args, **kwargs):
            raise AssertionError("a base was composed again in the worker")

        monkeypatch.setattr(ConfigLoaderImpl, "load_configuration", compose)
        cfg = worker.load_sweep_config(later, job)
        assert _comparable(cfg) == _comparable(theirs) and cfg.seed == 6
    finally:
        compose_cache._BASES.clear()
        compose_cache._BASES.update(kept)
        Singleton.set_state = hydras


def test_a_worker_that_receives_the_loader_keeps_its_plugins_from_job_to_job(loaders):
    # Hydra's launchers call Singleton.set_state before every job, which finds every
    # plugin again; a worker that received the loader keeps the plugins it found.
    import pickle

    from hydra.core.plugins import Plugins
    from hydra.core.singleton import Singleton
    from hydra.plugins.launcher import Launcher

    hydras = Singleton.__dict__["set_state"]
    sent = pickle.dumps(loaders[2])  # by the parent, as a launcher sends it
    try:
        Singleton.set_state(Singleton.get_state())
        first = Plugins.instance()
        Singleton.set_state(Singleton.get_state())
        assert Plugins.instance() is not first  # Hydra's own: found again
        pickle.loads(sent)  # as a launcher's worker receives it
        first = Plugins.instance()
        for _ in range(2):
            Singleton.set_state(Singleton.get_state())
            assert Plugins.instance() is first
        names = {c.__name__ for c in Plugins.instance().discover(Launcher)}
        assert {"JoblibLauncher", "BasicLauncher"} <= names  # still every plugin
    finally:
        Singleton.set_state = hydras


# -- a command line composed once (compose_cache.compose_once_per_command) --------------
@pytest.fixture
def no_global_hydra():
    """Hydra not initialized for the test, as a command line starts (the module's
    ``loaders`` may hold it initialized on this worker); put back after it."""
    gh = GlobalHydra.instance()
    held = gh.hydra if gh.is_initialized() else None
    gh.clear()
    yield
    GlobalHydra.instance().clear()
    if held is not None:
        GlobalHydra.instance().initialize(held)


@pytest.fixture
def hydras(monkeypatch, no_global_hydra):
    """Hydra's own ``load_configuration``, put back after the test (which wraps it)."""
    hydras = ConfigLoaderImpl.load_configuration
    monkeypatch.setattr(ConfigLoaderImpl, "load_configuration", hydras)
    return hydras


@pytest.mark.parametrize(("overrides", "mode", "extra"), [
    ([], RunMode.RUN, ["hydra.mode=RUN"]),
    (["learner=cnm", "seed=3", "hydra.job.name=other", "+extra_key=5"], RunMode.RUN,
     ["hydra.mode=RUN"]),
    (["learner=hcnm,cnm", "seed=1,2"], RunMode.MULTIRUN, ["hydra.mode=MULTIRUN"]),
    (["+experiment=paper"], RunMode.MULTIRUN, []),  # the experiment sets hydra.mode
], ids=["defaults", "values", "multirun", "experiment"])
def test_a_command_line_is_composed_once_as_hydra_composes_it_twice(
        monkeypatch, hydras, overrides, mode, extra):
    """Hydra's own sequence (``hydra.main``: ``get_mode``, then the run's or the sweep's
    composition with the mode appended) composes once, and gives Hydra's config."""
    compose_cache.compose_once_per_command()
    compose_cache.compose_once_per_command()  # idempotent: wrapped once
    calls = []
    impl = ConfigLoaderImpl._load_configuration_impl
    monkeypatch.setattr(ConfigLoaderImpl, "_load_configuration_impl",
                        lambda self, *a, **k: calls.append(a) or impl(self, *a, **k))
    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        h = GlobalHydra.instance().hydra
        got = h.get_mode("config", list(overrides))
        assert got == (RunMode.MULTIRUN if "+experiment=paper" in overrides else None)
        ours = h.compose_config("config", [*overrides, *extra], run_mode=mode)
        assert len(calls) == 1
        theirs = hydras(h.config_loader, "config", [*overrides, *extra], mode)
    assert _comparable(ours) == _comparable(theirs)
    assert _flags(ours) == _flags(theirs)


def _refused_as_by_hydra(conf: Path, hydras, overrides: list[str]) -> str:
    """A run's composition of ``overrides`` that Hydra refuses, refused again with the
    same message after ``get_mode`` composed it through the wrapped loader; the message."""
    run = [*overrides, "hydra.mode=RUN"]
    with initialize_config_dir(config_dir=str(conf), version_base=None):
        h = GlobalHydra.instance().hydra
        with pytest.raises(ConfigCompositionException) as theirs:
            hydras(h.config_loader, "config", run, RunMode.RUN)
        compose_cache.compose_once_per_command()
        assert h.get_mode("config", list(overrides)) is None  # composed: nothing refused
        with pytest.raises(ConfigCompositionException) as ours:
            h.compose_config("config", run, run_mode=RunMode.RUN)
    assert str(ours.value) == str(theirs.value)
    return str(ours.value)


def test_a_sweep_override_without_multirun_still_fails_as_in_hydra(hydras):
    assert "--multirun" in _refused_as_by_hydra(CONF, hydras, ["seed=1,2"])


def test_only_the_composition_after_get_mode_is_reused(hydras):
    """Another command line, or a second composition of the same one, is Hydra's own."""
    compose_cache.compose_once_per_command()
    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        h = GlobalHydra.instance().hydra
        h.get_mode("config", ["seed=3"])
        other = h.compose_config("config", ["seed=4", "hydra.mode=RUN"], run_mode=RunMode.RUN)
        assert other.seed == 4
        h.get_mode("config", ["seed=3"])
        first = h.compose_config("config", ["seed=3", "hydra.mode=RUN"], run_mode=RunMode.RUN)
        second = h.compose_config("config", ["seed=3", "hydra.mode=RUN"], run_mode=RunMode.RUN)
        assert first is not second and _comparable(first) == _comparable(second)


def test_a_missing_choice_get_mode_skipped_is_refused_by_the_run_as_in_hydra(
        hydras, tmp_path):
    (tmp_path / "db").mkdir()
    (tmp_path / "db" / "a.yaml").write_text("x: 1\n")
    (tmp_path / "config.yaml").write_text("defaults:\n  - db: ???\n  - _self_\n")
    assert "db" in _refused_as_by_hydra(tmp_path, hydras, [])


# -- composition.compose: once per config-group choice in a process ------------------------------
APP_JOBS = [
    [],
    ["seed=3", "learner=cnm", "learner.cooling=0.95"],
    ["learner=cnm", "seed=4", "learner.mover_cooling=0.95", "env=dynamic"],  # same groups
    ["env=static", "+env.scale=0.6", "subtasks.sectors=min", "sim.recovery=end"],
    ["~learner/tuned@learner", "learner=hrlm", "learner.eps_decay=0.5"],
    ["+experiment=readings", "experiment.reading=sides_behind", "experiment.arm=utrap_hrlm"],
    ["env=tests/scenes/polygon_movers.yaml", "seed=2"],  # a scene by path
    ["learner=hcnm", "seed=1"],  # a base an earlier job composed, other values
]


def _hydras(overrides: list[str]) -> DictConfig:
    """What ``composition.compose`` gives, composed by Hydra from scratch every time."""
    from hydra import compose as hydra_compose

    from hcnm_lab.config.composition import CONF_DIR
    from hcnm_lab.config.scene_file import path_overrides, resolve

    ovs = path_overrides(overrides)
    with initialize_config_dir(CONF_DIR, version_base="1.3"):
        return resolve(hydra_compose("config", overrides=ovs, return_hydra_config=True), ovs)


def test_apps_compose_reuses_a_base_and_gives_hydras_config(monkeypatch, no_global_hydra):
    """Every job twice, in two orders: the config is Hydra's, key for key; a base is
    composed once per config-group choice, and a job's changes never reach the next."""
    from omegaconf import OmegaConf

    from hcnm_lab.config.composition import compose

    monkeypatch.chdir(Path(__file__).parents[1])
    monkeypatch.setattr(compose_cache, "_APP_BASES", {})
    composed = []
    real = compose_cache.compose_reusing

    def counting(lines, overrides, where=None):
        def compose_lines(ovs):
            composed.append(tuple(ovs))
            return lines(ovs)
        return real(compose_lines, overrides, where)

    monkeypatch.setattr(compose_cache, "compose_reusing", counting)
    theirs = {tuple(job): OmegaConf.to_container(_hydras(job)) for job in APP_JOBS}
    for job in [*APP_JOBS, *reversed(APP_JOBS)]:
        mine = compose(job)
        assert OmegaConf.to_container(mine) == theirs[tuple(job)], job
        mine.seed = -1  # a job changes its copy
        mine.learner.name = "changed"
    # one base per group choice, each composed once for the 16 jobs: (), cnm, cnm and
    # dynamic (in the job's order), static, the tuned values deleted and hrlm, readings,
    # hcnm; a scene by path is a value (env.file) on the base ()
    assert len(composed) == len(set(composed)) == 7
    assert ("learner=cnm", "env=dynamic") in composed and ("learner=hcnm",) in composed


def test_a_phase_composed_in_a_running_app_reuses_a_base_and_gives_hydras(
        monkeypatch, no_global_hydra):
    """A multi-phase job's phases (``app._run_job``): Hydra's ``compose`` inside the
    running app, without the hydra block, once per group choice, each config Hydra's."""
    from hydra import compose as hydra_compose
    from omegaconf import OmegaConf

    monkeypatch.setattr(compose_cache, "_APP_BASES", {})
    calls = []

    def composed(lines):
        calls.append(tuple(lines))
        return hydra_compose(config_name="config", overrides=lines)

    jobs = [["seed=1", "env=static", "learner=hcnm"],
            ["seed=2", "env=static", "learner=hcnm", "+env.scale=0.6"],
            ["seed=1", "env=dynamic", "learner=hcnm", "learner.cooling=0.95",
             "learner.init_from=/tmp/x.json"]]
    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        for job in [*jobs, *jobs]:
            mine = compose_cache.compose_reusing(composed, job, where="phase")
            hydras = hydra_compose(config_name="config", overrides=job)
            assert OmegaConf.to_yaml(mine) == OmegaConf.to_yaml(hydras), job
    assert calls == [("env=static", "learner=hcnm"), ("env=dynamic", "learner=hcnm")]
