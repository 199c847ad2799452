"""Scenes kept anywhere, and a scene's name.

``+env.file=path/to/scene.yaml`` (the ``+`` is Hydra's for a key the config does not
have yet) reads the scene from that file instead of the ``env`` group, which still
selects ``conf/env/<name>.yaml`` with ``env=<name>``; other ``env.*`` overrides on the
command line apply on top of the file. :func:`hcnm_lab.config.composition.compose` (and so the
benchmarks) also takes ``env=path/to/scene.yaml`` and ``env.file=...``. A scene's
``name`` (its label in MLflow) defaults to its file name, and a ``name`` that differs
from it is an error.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf, open_dict

from hcnm_lab.core import files
from hcnm_lab.core.errors import ConfigError, shown


def is_scene_path(value: str) -> bool:
    """Whether an ``env=`` value names a file rather than a group option."""
    return value.endswith((".yaml", ".yml")) or "/" in value or os.sep in value


def path_overrides(overrides: Sequence[str]) -> list[str]:
    """``overrides`` with ``env=<path>`` and ``env.file=<path>`` written as
    ``+env.file=<path>``; beside a scene file, other ``env.<key>=`` become
    ``++env.<key>=``, so that keys the default scene lacks may be set too."""
    out = []
    for o in overrides:
        if o.startswith("env=") and is_scene_path(o[4:]):
            o = f"+env.file={o[4:]}"
        elif o.startswith("env.file="):
            o = f"+{o}"
        out.append(o)
    if any(o.startswith("+env.file=") for o in out):
        out = [f"++{o}" if o.startswith("env.") else o for o in out]
    return out


def load_scene(path: str, key: str = "env.file") -> dict[str, Any]:
    """The mapping in a scene YAML file.

    Raises:
        ConfigError: A file :func:`hcnm_lab.core.files.load_yaml` refuses (missing, not a
            regular file, past a bound, not UTF-8, a YAML error with line and column), or
            one that does not hold a mapping.
    """
    p = Path(path).expanduser()
    data = files.load_yaml(p, key, "scene file")
    if not isinstance(data, dict):
        raise ConfigError(key, f"{p}: a scene file must hold a mapping (name, arena, start, "
                          "goal, ...)")
    return OmegaConf.to_container(OmegaConf.create(data))


def resolve(cfg: DictConfig, overrides: Sequence[str] = (),
            choice: str | None = None) -> DictConfig:
    """Read ``env.file`` into ``cfg.env`` and check or default ``env.name``, in place.

    Its result depends on its arguments only (a Hydra job's overrides are passed in by
    the app, :func:`hcnm_lab.app.job_overrides`, never read here from Hydra's state), and
    on a resolved ``cfg`` it changes nothing.

    Args:
        cfg: A composed config (its ``hydra`` block, if there, is read and dropped).
        overrides: The overrides ``cfg`` was composed with; ``env.*`` ones are applied
            again on top of the file, and the scene's round limit is the one
            :func:`round_time_limit` gives.
        choice: The ``env`` group option the scene was selected by (its file name).

    Returns:
        ``cfg``, changed in place so that whatever logs it records the scene used.

    Raises:
        ConfigError: A bad file (see :func:`load_scene`) or a name that is not the
            scene's file name.
    """
    if "hydra" in cfg:
        choice = choice or cfg.hydra.runtime.choices.get("env")
        with open_dict(cfg):
            del cfg["hydra"]
    env = cfg.get("env")
    if not isinstance(env, DictConfig):
        return cfg
    if env.get("file"):
        _read_file(cfg, Path(str(env.file)).expanduser(), overrides)
    elif choice and not env.get("source"):
        if env.get("name") is None:
            with open_dict(env):
                env.name = choice
        _check_name(env.name, choice, f"env={choice} ({choice}.yaml)")
    _decide_scene_limit(cfg, overrides)
    return cfg


def _decide_scene_limit(cfg: DictConfig, overrides: Sequence[str]) -> None:
    """A scene's own round limit replaced by :func:`round_time_limit`'s choice, so that
    :func:`hcnm_lab.config.settings.settings_from` sees the decision without the overrides."""
    env, sim = cfg.env, cfg.get("sim") or {}
    if env.get("round_time_limit_s") is not None and sim.get("round_time_limit_s") is not None:
        with open_dict(env):
            env.round_time_limit_s = round_time_limit(sim.round_time_limit_s,
                                                      env.round_time_limit_s, overrides)


def _read_file(cfg: DictConfig, path: Path, overrides: Sequence[str]) -> None:
    """``cfg.env`` replaced by the scene file at ``path`` (named by its file), the
    command line's ``env.*`` overrides applied again on top."""
    data = load_scene(str(path))
    stem = path.stem
    _check_name(data.get("name"), stem, f"the scene file {path.name}")
    data.setdefault("name", stem)
    data["source"] = str(path.resolve())
    data["file"] = None
    with open_dict(cfg):
        cfg.env = data
        for key, value in _env_overrides(overrides):
            OmegaConf.update(cfg, key, value, force_add=True)
    _check_name(cfg.env.get("name"), stem, f"the scene file {path.name}")


def round_time_limit(sim: Any, scene: Any, overrides: Sequence[str] = ()) -> Any:
    """The round's time limit, by the one rule: ``sim.round_time_limit_s`` given on the
    command line beats the scene's own ``round_time_limit_s``, which beats ``sim``'s
    (conf/config.yaml).

    Args:
        sim: ``sim.round_time_limit_s`` as composed.
        scene: The scene's own limit (``env.round_time_limit_s``), None if it has none.
        overrides: The command line's overrides.

    Returns:
        The winning value as given (checked where its key is:
        :class:`~hcnm_lab.core.schema.SimCfg`, or :func:`hcnm_lab.config.validate.validate_blocks`
        for the scene's).
    """
    given = any(o.lstrip("+").startswith("sim.round_time_limit_s=") for o in overrides)
    return sim if given or scene is None else scene


def _check_name(name: Any, expected: str, selected_by: str) -> None:
    if name is not None and str(name) != expected:
        raise ConfigError("env.name", f"{shown(name)} is not the name of {selected_by}; a scene "
                          f"is named by its file: write name: {expected} or leave name out")


def _env_overrides(overrides: Sequence[str]) -> list[tuple[str, Any]]:
    """(key, value) of each ``env.<key>=value`` override other than ``env.file``."""
    picked = [o for o in overrides
              if o.lstrip("+").startswith("env.") and not o.lstrip("+").startswith("env.file=")]
    if not picked:
        return []
    from hydra.core.override_parser.overrides_parser import OverridesParser

    parsed = OverridesParser.create().parse_overrides(picked)
    return [(o.key_or_group, o.value()) for o in parsed if not o.is_delete()]
