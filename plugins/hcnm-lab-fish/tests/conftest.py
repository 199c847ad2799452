"""Fixtures for the fish plugin's tests: composed configs and a site without the plugin."""

from __future__ import annotations

import importlib.metadata
import subprocess
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402

PLUGIN_DISTS = ("hcnm-lab-fish",)


@pytest.fixture(scope="session")
def compose_cfg():
    """Compose the app's config (plugins loaded) with overrides, tracking off."""
    from hcnm_lab_fish.navigation import compose

    def make(*overrides: str):
        return compose(["tracking=none", *overrides])

    return make


@pytest.fixture(scope="session")
def site_without_plugin(tmp_path_factory) -> Path:
    """A site-packages view with every installed package except this plugin.

    The view is a directory of symlinks to the real site-packages entries, leaving out
    the plugin's ``.dist-info`` (so its entry point is gone) and its ``.pth`` (so neither
    its package nor its Hydra search-path plugin can be imported): to Python started with
    ``-S`` and this directory as its only site, the plugin is not installed.
    """
    view = tmp_path_factory.mktemp("site_without_fish")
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
