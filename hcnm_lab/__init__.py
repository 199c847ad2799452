"""HCNM Lab: a discrete-event experiment framework for the hierarchical cognitive
navigation model of Cai et al. (HCNM) and its baselines.

Where things live (docs/layout.md has every module): ``core`` what every part builds on;
the model in ``engine``, ``sensing``, ``learning`` and ``runner`` (with ``planning``'s
shortest paths); ``config`` from YAML and the command line to a built world; ``tracking``
where a run's records go; ``report`` the comparisons read back from the store; ``figures``
the drawing. The other top-level modules are commands (``python -m hcnm_lab.<name>``:
``app``, ``study``, ``draw``, ``render``, ``tune``, ``bench``) and what other programs load
(``gym`` for Gymnasium, ``testing`` for pytest)."""

__version__ = "0.1.0"
