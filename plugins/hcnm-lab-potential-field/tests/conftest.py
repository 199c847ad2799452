"""Fixtures for the potential-field plugin's tests: configs, scenes, a site without it."""

from __future__ import annotations

import importlib.metadata
import subprocess
import sys
from pathlib import Path

import pytest
from omegaconf import OmegaConf

HERE = Path(__file__).resolve().parent
PLUGIN_DISTS = ("hcnm-lab-potential-field",)


@pytest.fixture(scope="session")
def compose_cfg():
    """Compose the app's config (plugins loaded) with overrides, tracking off; an
    ``env_file`` replaces the env block with a YAML scene beside the tests."""
    from hcnm_lab.app import CONF_DIR
    from hcnm_lab.plugins import load_plugins
    from hydra import compose, initialize_config_dir

    load_plugins()

    def make(*overrides: str, env_file: str | None = None):
        with initialize_config_dir(CONF_DIR, version_base="1.3"):
            cfg = compose("config", overrides=["tracking=none", *overrides])
        if env_file:
            cfg.env = OmegaConf.load(HERE / env_file)
        return cfg

    return make


@pytest.fixture(scope="session")
def site_without_plugin(tmp_path_factory) -> Path:
    """A site-packages view without this plugin's ``.dist-info`` and ``.pth``: to Python
    started with ``-S`` and this directory as its only site, it is not installed."""
    view = tmp_path_factory.mktemp("site_without_potential_field")
    hidden, site_dir = set(), None
    for name in PLUGIN_DISTS:
        dist = importlib.metadata.distribution(name)
        site_dir = Path(dist.locate_file(""))
        hidden |= {f.parts[0] for f in dist.files or ()}
    assert site_dir is not None and hidden
    for entry in site_dir.iterdir():
        if entry.name not in hidden:
            (view / entry.name).symlink_to(entry)
    return view


@pytest.fixture(scope="session")
def run_without_plugin(site_without_plugin, tmp_path_factory):
    """Run Python ``code`` (argv: ``args``) with the view as the only site directory, in
    a scratch directory (a Hydra job's outputs land there, not in the source tree)."""
    boot = "import site, sys; site.addsitedir(sys.argv.pop(1)); del sys.argv[0]\n"
    cwd = tmp_path_factory.mktemp("run_without_plugin")

    def run(code: str, *args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-S", "-c", boot + code,
                               str(site_without_plugin), "-c", *args],
                              capture_output=True, text=True, timeout=120, cwd=cwd)

    return run
