"""Fixtures for the SB3 plugin's tests: the plugin-test fixtures of hcnm_lab.testing, for
this plugin's distribution."""

from __future__ import annotations

import pytest
from hcnm_lab.testing import compose_cfg, run_without_plugin, site_without_plugin, store_at  # noqa: F401


@pytest.fixture(scope="session")
def plugin_dists() -> tuple[str, ...]:
    """The distributions ``site_without_plugin`` hides."""
    return ("hcnm-lab-sb3",)
