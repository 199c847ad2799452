"""HCNM Lab plugin: Stable-Baselines3's deep RL algorithms as learners.

``learner=dqn``, ``learner=ppo`` and ``learner=a2c`` (and any other SB3 algorithm by
``learner=sb3 learner.algorithm=<Name>``) choose among the same leaf behaviours as the
single CNM, in the same scenes, rounds and records as every learner
(:mod:`hcnm_lab_sb3.learner`). Installing the package adds the configs (through
:mod:`hydra_plugins.hcnm_lab_sb3_searchpath`) and the learners to
:data:`hcnm_lab.core.registry.LEARNERS` (through :func:`register`, the entry point in group
``hcnm_lab.plugins``). The core package stays free of torch.
"""

from __future__ import annotations

__version__ = "0.1.0"

#: The registry names this plugin adds; ``sb3`` takes its algorithm from the config.
NAMES = ("dqn", "ppo", "a2c", "sb3")


def register() -> None:
    """Register the SB3 learners (called once by :func:`hcnm_lab.config.plugins.load_plugins`)."""
    from hcnm_lab.core.registry import LEARNERS

    from hcnm_lab_sb3.learner import Sb3Learner, Sb3Params

    for name in NAMES:
        LEARNERS.register(name, Sb3Learner, params=Sb3Params,
                          label="SB3" if name == "sb3" else name.upper())
