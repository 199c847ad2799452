"""Fixtures for the potential-field plugin's tests: configs, scenes, a site without it."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest
from omegaconf import OmegaConf

HERE = Path(__file__).resolve().parent
PLUGIN_DISTS = ("hcnm-lab-potential-field",)


@pytest.fixture(scope="session")
def compose_cfg():
    """Compose the app's config (plugins loaded) with overrides, tracking off; an
    ``env_file`` replaces the env block with a YAML scene beside the tests."""
    from hcnm_lab.app import compose

    def make(*overrides: str, env_file: str | None = None):
        cfg = compose(["tracking=none", *overrides])
        if env_file:
            cfg.env = OmegaConf.load(HERE / env_file)
        return cfg

    return make


@pytest.fixture(scope="session")
def site_without_plugin(tmp_path_factory) -> Path:
    """A site-packages view without this plugin (:func:`hcnm_lab.testing.site_without`)."""
    from hcnm_lab.testing import site_without

    return site_without(PLUGIN_DISTS, tmp_path_factory.mktemp("site_without_potential_field"))


@pytest.fixture(scope="session")
def run_without_plugin(site_without_plugin, tmp_path_factory):
    """Run Python ``code`` (argv: ``args``) with the view as the only site directory, in
    a scratch directory (:func:`hcnm_lab.testing.run_without`)."""
    from hcnm_lab.testing import run_without

    cwd = tmp_path_factory.mktemp("run_without_plugin")

    def run(code: str, *args: str) -> subprocess.CompletedProcess:
        return run_without(site_without_plugin, code, *args, cwd=cwd)

    return run
