"""The config pipeline: the path from the YAML of ``conf/`` and the command line's
overrides to checked settings and built objects (a ready :class:`hcnm_lab.runner.World`).

- ``composition``: ``compose(overrides)`` and ``CONF_DIR``, composing outside a Hydra job
- ``compose_cache``: a sweep's jobs (and a process's configs) composed once per group choice
- ``scene_file``: scenes kept anywhere (``env=path/to/scene.yaml``), and a scene's name
- ``settings``: a composed config -> typed, checked ``Settings``
- ``validate``: checks across blocks that types cannot express: sizes, geometry, reachability
- ``build``: ``Settings`` -> ``World``
- ``assemble``: overrides -> config -> ``Settings`` -> ``World`` outside a Hydra job; ``one_run``
- ``experiments``: experiments of several phases (transfer) and readings

Here too: ``plugins`` (the registries filled: built-ins and entry points) and ``seedsets``
(tuning seeds never reported). The typed config blocks (:mod:`hcnm_lab.core.schema`)
and Hydra's private API (:mod:`hcnm_lab.core.hydra_internals`) are in ``core``: the
engine, the sensing and the learners build on the first, the tracking's sweep glue on the
second, and this pipeline on both, so neither can live here without a cycle between
packages (``tests/test_architecture.py``).

Nothing is imported or re-exported here: import each module by its own name
(``from hcnm_lab.config.settings import settings_from``), so that importing one costs no
other and no cycle runs through this file.
"""
