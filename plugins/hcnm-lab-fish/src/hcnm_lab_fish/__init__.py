"""HCNM Lab plugin: the robotic fish of Sec. 4.3 (Eq. 27) and its pond (Figs. 15-16).

Installing the package adds ``robot=fish``, ``env=fishpond``, ``subtasks=pond`` and
``+experiment=fish`` to the app (configs through :mod:`hydra_plugins.hcnm_lab_fish_searchpath`)
the robot ``fish`` to :data:`hcnm_lab.core.registry.ROBOTS` and the report section
``fish_navigation`` (Fig. 18, :mod:`hcnm_lab_fish.report_section`) to
:data:`hcnm_lab.core.registry.REPORT_SECTIONS` (through :func:`register`, the entry point in
group ``hcnm_lab.plugins``).
"""

from __future__ import annotations

__version__ = "0.1.0"

#: Hydra search-path entry holding this plugin's config groups.
CONF_PATH = "pkg://hcnm_lab_fish.conf"


def register() -> None:
    """Register the robot ``fish`` and the report section ``fish_navigation`` (Fig. 18)
    (called once by :func:`hcnm_lab.config.plugins.load_plugins`)."""
    from hcnm_lab.core.registry import REPORT_SECTIONS, ROBOTS

    from hcnm_lab_fish.fish import FishCfg, FishRobot
    from hcnm_lab_fish.report_section import fish_navigation

    ROBOTS.register("fish", FishRobot, params=FishCfg)
    REPORT_SECTIONS.register("fish_navigation", fish_navigation)
