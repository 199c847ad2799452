"""HCNM Lab plugin: ``learner=potential_field``, a classical non-learning baseline.

An artificial potential field controller (:mod:`hcnm_lab_potential_field.field`) choosing
among the same behaviours as HCNM. Installing the package adds the config
``learner=potential_field`` (through :mod:`hydra_plugins.hcnm_lab_potential_field_searchpath`)
and the learner to :data:`hcnm_lab.core.registry.LEARNERS` (through :func:`register`, the entry
point in group ``hcnm_lab.plugins``). Nothing in ``hcnm_lab`` had to change for it.
"""

from __future__ import annotations

__version__ = "0.1.0"


def register() -> None:
    """Register the learner ``potential_field`` (called once by
    :func:`hcnm_lab.config.plugins.load_plugins`)."""
    from hcnm_lab.core.registry import LEARNERS

    from hcnm_lab_potential_field.field import PotentialField, PotentialFieldParams

    LEARNERS.register("potential_field", PotentialField, params=PotentialFieldParams,
                      label="potential field")
