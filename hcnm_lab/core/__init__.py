"""What every part of the lab builds on, the model included: it imports nothing of the
lab outside this package, so the engine, the sensing and the learners can use it.

- ``errors``: one-line errors a user can fix
- ``foreign_errors``: one line for what Hydra, OmegaConf, YAML, the OS and joblib raise
  at a user's input (the app prints it)
- ``files``: files written whole or not at all, every file read through one bounded loader
- ``registry``: registries by kind (plugins add to them: ``hcnm_lab.config.plugins``)
- ``schema``: the typed config blocks; each checks its own choices and ranges when built
- ``metrics``: every record's name; ``layout``: a run's scene and learner as plain data
- ``compiled``: the numba kernels' decorator and their on-disk cache
- ``memo``: what a process computes once per content
- ``startup``: a process's imports without the cyclic garbage collector
- ``hydra_internals``: every part of Hydra's private API the project uses

Nothing is imported or re-exported here: import each module by its own name
(``from hcnm_lab.core.errors import UserError``), so that importing one costs no other.
"""
