"""Helpers for tests: run Python as if a plugin were not installed; wait on a state;
the fixtures every plugin's tests share.

A plugin's tests check that without it the app says which names exist (the plugin's
names are absent and the error lists the known ones). :func:`site_without` builds a
site-packages view without the plugin's distributions and :func:`run_without` runs
Python with that view as its only site directory. :func:`wait_for` waits until a
running process has written a file (a stored round), not for its console output.
:func:`small_disk` mounts a small tmpfs for a test to fill (a full disk).
:func:`conf_block` builds a config block from conf/, where its defaults are written.

Loaded as a pytest plugin (``-p hcnm_lab.testing`` in pyproject.toml), it compiles the
project to bytecode before the session (:func:`pytest_sessionstart`), collects without
the cyclic garbage collector (:func:`pytest_collection`), and holds the
rule :data:`REQUIRE_ALL`: under ``HCNM_REQUIRE_ALL=1`` (CI) a skipped test fails.

A plugin's ``tests/conftest.py`` imports the fixtures :func:`compose_cfg`, :func:`store_at`,
:func:`site_without_plugin` and :func:`run_without_plugin` from here and defines one of
its own, ``plugin_dists``: the distributions to hide.
"""

from __future__ import annotations

import importlib.metadata
import os
import shutil
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pytest

#: Makes ``sys.argv[1]`` the only site directory, then drops it and the ``-c`` marker.
_BOOT = "import site, sys; site.addsitedir(sys.argv.pop(1)); del sys.argv[0]\n"


def site_without(dists: Sequence[str], view: Path) -> Path:
    """Fill ``view`` with symlinks to every entry of site-packages except those of the
    distributions ``dists`` (their ``.dist-info``, so their entry points are gone, and
    their ``.pth``, so nothing of them can be imported). Returns ``view``."""
    hidden, site_dir = set(), None
    for name in dists:
        dist = importlib.metadata.distribution(name)
        site_dir = Path(dist.locate_file(""))
        hidden |= {f.parts[0] for f in dist.files or ()}
    if site_dir is None or not hidden:
        raise ValueError(f"site_without: no installed files for {list(dists)}")
    for entry in site_dir.iterdir():
        if entry.name not in hidden:
            (view / entry.name).symlink_to(entry)
    return view


def run_without(site: Path, code: str, *args: str, cwd: Path,
                timeout: float = 120) -> subprocess.CompletedProcess:
    """Run Python ``code`` (argv: ``args``) started with ``-S`` and ``site`` as its only
    site directory, in ``cwd`` (a Hydra job's outputs land there)."""
    return subprocess.run([sys.executable, "-S", "-c", _BOOT + code, str(site), "-c", *args],
                          capture_output=True, text=True, timeout=timeout, cwd=cwd)


def processes(*words: str, cwd_under: Path | None = None) -> list[int]:
    """The live processes (Linux /proc) whose command line holds every one of ``words``
    and, if ``cwd_under`` is given, whose working directory lies under it."""
    found = []
    for proc in Path("/proc").glob("[0-9]*"):
        try:
            cmd = (proc / "cmdline").read_bytes()
            if all(w.encode() in cmd for w in words) and (
                    cwd_under is None
                    or Path(os.readlink(proc / "cwd")).is_relative_to(cwd_under)):
                found.append(int(proc.name))
        except OSError:
            continue
    return found


def wait_for(pattern: str, d: Path, proc: subprocess.Popen, timeout: float = 90) -> Path:
    """The first file matching ``pattern`` under ``d``, once the running ``proc`` wrote
    it; fails if ``proc`` ends first or ``timeout`` seconds pass."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        hits = sorted(d.glob(pattern))
        if hits:
            return hits[0]
        if proc.poll() is not None:
            raise AssertionError(f"the process ended ({proc.returncode}) before {pattern} "
                                 f"appeared under {d}")
        time.sleep(0.05)
    raise AssertionError(f"{pattern} did not appear under {d} within {timeout} s")


def small_disk(d: Path, size: str, request: pytest.FixtureRequest) -> Path:
    """Mount a tmpfs of ``size`` (``1300k``) at ``d``, unmounted when the test ends: a
    real disk to fill. Skips the test where this process may not mount one (it needs
    root). ``resize(d, size)`` gives it more room."""
    d.mkdir(parents=True, exist_ok=True)
    if os.geteuid() != 0 or subprocess.run(
            ["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(d)],
            capture_output=True).returncode != 0:
        pytest.skip("cannot mount a tmpfs here (needs root): no small disk to fill")
    request.addfinalizer(lambda: subprocess.run(["umount", "-l", str(d)], capture_output=True))
    return d


def resize(d: Path, size: str) -> None:
    """Give the tmpfs :func:`small_disk` mounted at ``d`` the room ``size``."""
    subprocess.run(["mount", "-o", f"remount,size={size}", str(d)], check=True)


def conf_values(key: str, *overrides: str) -> dict[str, Any]:
    """Block ``key`` of the app's config composed with ``overrides`` (conf/, where every
    default is written once), as a plain dict."""
    from omegaconf import OmegaConf

    from hcnm_lab.config.composition import compose

    return OmegaConf.to_container(compose(["tracking=none", *overrides])[key], resolve=True)


def conf_block(schema: type, key: str, *overrides: str, **changes: Any) -> Any:
    """:func:`conf_values` built as ``schema`` with ``changes`` on top: how a test makes a
    block, since the schema holds the types and bounds but no values."""
    from hcnm_lab.config.settings import typed

    return typed(schema, {**conf_values(key, *overrides), **changes}, key)


@pytest.fixture(scope="session")
def compose_cfg():
    """Compose the app's config (plugins loaded) with overrides, tracking off; an
    ``env_file`` (a path) replaces the env block with that YAML scene."""
    from omegaconf import OmegaConf

    from hcnm_lab.config.composition import compose
    from hcnm_lab.config.scene_file import load_scene

    def make(*overrides: str, env_file: str | Path | None = None):
        cfg = compose(["tracking=none", *overrides])
        if env_file:
            cfg.env = OmegaConf.create(load_scene(str(env_file)))
        return cfg

    return make


@pytest.fixture(scope="session")
def store_at(tmp_path_factory):
    """``store_at(db)`` puts an empty MLflow store, created and migrated, at path ``db`` and
    returns its URI. MLflow makes a fresh SQLite store by running its schema migrations
    (about 2 s of CPU); the store is made once per test process and copied, so a test
    that needs a real store, and is not about making one, does not pay for it again."""
    made: list[Path] = []

    def make(db: Path) -> str:
        if not made:
            from hcnm_lab.tracking import environment

            environment.apply()
            from mlflow import MlflowClient

            made.append(tmp_path_factory.mktemp("migrated_store") / "mlflow.db")
            MlflowClient(f"sqlite:///{made[0]}").search_experiments()
        db.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(made[0], db)
        return f"sqlite:///{db}"

    return make


@pytest.fixture(scope="session")
def site_without_plugin(plugin_dists, tmp_path_factory) -> Path:
    """A site-packages view without the distributions ``plugin_dists`` (the requesting
    plugin's conftest names them; :func:`site_without`)."""
    return site_without(plugin_dists, tmp_path_factory.mktemp("site_without_plugin"))


@pytest.fixture(scope="session")
def run_without_plugin(site_without_plugin, tmp_path_factory):
    """Run Python ``code`` (argv: ``args``) with the view as the only site directory, in
    a scratch directory (:func:`run_without`)."""
    cwd = tmp_path_factory.mktemp("run_without_plugin")

    def run(code: str, *args: str) -> subprocess.CompletedProcess:
        return run_without(site_without_plugin, code, *args, cwd=cwd)

    return run


#: How much slower than the 2-core machine the tests' time bounds were set on this one is
#: (``HCNM_TEST_SLOWDOWN``, default 1). A bound such as "fails within 60 s" tells seconds
#: from MLflow's retries of many minutes, with room for a loaded machine; on a machine
#: several times slower, set the factor instead of editing bounds.
SLOWDOWN = float(os.environ.get("HCNM_TEST_SLOWDOWN", "1"))


def within(seconds: float) -> float:
    """A time bound of ``seconds`` on the reference machine, here (:data:`SLOWDOWN`)."""
    return seconds * SLOWDOWN


#: ``HCNM_REQUIRE_ALL=1`` (set by .ci/run): a test that would be skipped fails instead. The
#: skips are the real parts a machine may lack (a browser, mount rights for a full disk,
#: chattr for a read-only store); CI must have them all, so a skip there is a defect.
REQUIRE_ALL = os.environ.get("HCNM_REQUIRE_ALL") == "1"


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    rep = outcome.get_result()
    if REQUIRE_ALL and rep.skipped and not hasattr(rep, "wasxfail"):
        reason = rep.longrepr[2] if isinstance(rep.longrepr, tuple) else str(rep.longrepr)
        rep.outcome = "failed"
        rep.longrepr = f"skipped, and HCNM_REQUIRE_ALL=1 allows no skip: {reason}"


@pytest.hookimpl(hookwrapper=True)
def pytest_collection(session):
    """Collect with the cyclic garbage collector off, then freeze what collecting loaded
    (:func:`hcnm_lab.core.startup.loading`, as a command's entry point does). Collecting
    imports every test module, and with them MLflow, Hydra, pandas and matplotlib; the
    collector, traversing that whole heap again and again, took about a third of it, and
    afterwards every full collection of the tests' own garbage went through it again.
    Measured back to back on 2 cores: the fast tier 50.0 s with it on, 40.8 s with this;
    the whole suite 398.9 s and 388.3 s (CHANGELOG.md, 2026-12-25)."""
    from hcnm_lab.core.startup import loading

    with loading(freeze=True):
        yield


def pytest_sessionstart(session):
    """Compile the project's sources to bytecode once, before any worker or subprocess
    imports them. Where ``PYTHONDONTWRITEBYTECODE`` is set (this machine's environment
    sets it), Python never writes ``__pycache__`` itself, so each of the suite's several
    hundred processes (runs, helpers, sweeps, xdist workers) compiled every module it
    imported from source again: about 0.45 s of a one-round run's 3.1 s here. pip
    compiles what it installs, but not an editable install's sources. Reading bytecode is
    not affected by the variable, and a stale file is recompiled by its timestamp."""
    if hasattr(session.config, "workerinput"):
        return  # an xdist worker: the controller did it before starting it
    import compileall

    root = Path(__file__).resolve().parents[1]
    for d in (root / "hcnm_lab", root / "hydra_plugins", root / "plugins"):
        if d.is_dir():
            compileall.compile_dir(str(d), quiet=2, workers=1)
