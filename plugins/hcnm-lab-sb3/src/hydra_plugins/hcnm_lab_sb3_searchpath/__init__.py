"""Hydra discovers this package under the ``hydra_plugins`` namespace package."""
