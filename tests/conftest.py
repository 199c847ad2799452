"""Shared fixtures: composed configs. Tiny scenes are in scene_helpers.py (a module
name no plugin's tests share, unlike ``conftest``)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402

from hcnm_lab.app import compose  # noqa: E402


@pytest.fixture
def cfg_for():
    """Compose the app's config with overrides (tracking off)."""

    def make(*overrides: str):
        return compose(["tracking=none", *overrides])

    return make
