"""Puts the SB3 plugin's config groups on Hydra's search path."""

from hydra.core.config_search_path import ConfigSearchPath
from hydra.plugins.search_path_plugin import SearchPathPlugin


class HcnmLabSb3SearchPathPlugin(SearchPathPlugin):
    """Adds ``pkg://hcnm_lab_sb3.conf`` (learner/dqn, learner/ppo, ...)."""

    def manipulate_search_path(self, search_path: ConfigSearchPath) -> None:
        """Append the plugin's conf package, so the app's own configs win on a clash."""
        search_path.append(provider="hcnm-lab-sb3", path="pkg://hcnm_lab_sb3.conf")
