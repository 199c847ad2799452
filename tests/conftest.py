"""Shared fixtures: composed configs. Tiny scenes are in scene_helpers.py (a module
name no plugin's tests share, unlike ``conftest``)."""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402

from hcnm_lab.config.composition import compose  # noqa: E402
from hcnm_lab.testing import store_at  # noqa: E402, F401

#: pytester: a test runs pytest on a file it writes (the skip rule of hcnm_lab.testing).
pytest_plugins = ["pytester"]


@pytest.fixture
def cfg_for():
    """Compose the app's config with overrides (tracking off)."""

    def make(*overrides: str):
        return compose(["tracking=none", *overrides])

    return make


def pytest_xdist_auto_num_workers(config):
    """``-n auto``: one worker per core this process may run on, never more (a test that
    times a process, or waits on one, must not share its core with a third worker)."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") \
        else (os.cpu_count() or 1)


def pytest_collection_modifyitems(items):
    """The suite runs on every core (pytest-xdist, ``-n auto --dist loadgroup`` in
    pyproject.toml): the tests that share a module-scoped fixture (a real sweep, a batch of
    runs started together) are kept on one worker, so it is built once; the modules with
    slow tests are handed out first."""
    for item in items:
        info = getattr(item, "_fixtureinfo", None)
        if info is None:
            continue
        shared = sorted(name for name, defs in info.name2fixturedefs.items()
                        if defs and defs[-1].scope == "module" and name in item.fixturenames)
        if shared:
            item.add_marker(pytest.mark.xdist_group(f"{item.module.__name__}:{shared[0]}"))
    # The modules with slow tests first, so that the workers end on short tests together
    # instead of one waiting for the other's last sweep. A stable sort of whole modules:
    # a module's tests stay together, so its module-scoped fixtures are built once (pytest
    # tears them down when the next test is another module's).
    slow = {item.module.__name__ for item in items if item.get_closest_marker("slow")}
    items.sort(key=lambda item: item.module.__name__ not in slow)

