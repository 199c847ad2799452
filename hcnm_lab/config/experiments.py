"""Experiments of several phases, e.g. ``+experiment=transfer`` (Sec. 4.2.2).

The paper trains HCNM in the static scene, then adds the dynamic obstacle and goes on
learning with lambda = 0.95. Each phase is one run (one MLflow run, tagged with the
phase); every phase after the first warm-starts from the learner state the previous
phase saved (``learner.init_from``), which for HCNM keeps P and V and restarts the
temperature at T_0 (``learner.carry``, ``learner.restart_temperature``).

An experiment with ``arms`` runs, per job, the phases of the arm ``experiment.arm``; its
phase tags are ``<arm>/<phase>``, so the arms of one sweep (a from-scratch control and
the transfer ablations, conf/experiment/transfer.yaml) stay apart in the report.
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from hcnm_lab.core.errors import ConfigError


def phase_configs(cfg: DictConfig, job_overrides: list[str]) -> list[tuple[str, list[str]]]:
    """(phase name, overrides) for each phase of ``cfg.experiment.phases``.

    A phase's overrides come after the job's own, so ``seed=3`` or ``learner=hrlm`` on
    the command line hold for every phase while the phase picks its scene.
    """
    phases, prefix = _phases(cfg.experiment)
    out = []
    keep = [o for o in job_overrides if not o.lstrip("+~").startswith("experiment")]
    for i, ph in enumerate(phases):
        key = f"experiment.phases[{i}]"
        if not isinstance(ph, dict) or "name" not in ph:
            raise ConfigError(key, "each phase needs a name and a list of overrides")
        ovs = [*keep, *_override_list(f"{key}.overrides", ph.get("overrides"))]
        out.append((prefix + str(ph["name"]), [*ovs, *reading_overrides(cfg, ovs)]))
    return out


def _phases(exp: DictConfig) -> tuple[Any, str]:
    """The phases ``exp`` runs (with ``arms``, those of the arm ``experiment.arm``) and
    the prefix of their tags (``<arm>/``, else "")."""
    if not exp.get("arms"):
        return OmegaConf.to_container(exp.phases, resolve=True) or [], ""
    arms = OmegaConf.to_container(exp.arms, resolve=True)
    if exp.get("arm") not in arms:
        raise ConfigError("experiment.arm", f"must be one of {', '.join(arms)}; "
                          f"got {exp.get('arm')!r}")
    phases = arms[exp.arm]
    if not isinstance(phases, list):
        raise ConfigError(f"experiment.arms.{exp.arm}", "must be a list of phases")
    return phases, f"{exp.arm}/"


def _override_list(key: str, ovs: Any) -> list[str]:
    """``ovs`` (none if empty), checked to be a list of override strings; ``key`` names
    it in the error."""
    ovs = ovs or []
    if not isinstance(ovs, list) or not all(isinstance(o, str) for o in ovs):
        raise ConfigError(key, "must be a list of 'key=value' strings")
    return ovs


def reading_overrides(cfg: DictConfig, overrides: list[str]) -> list[str]:
    """The overrides of the reading ``experiment.reading`` names in
    ``experiment.readings`` (none without one), for the learner ``overrides`` choose
    (else the config's): a reading lists overrides for every learner under ``all`` and
    for one learner under its name (``learner.mover_cooling`` exists for HCNM and the
    single CNM only; HRLM has no lambda). A reading with ``retuned: <name>`` adds, after
    them, the values the tuner chose for that learner under the reading
    (``conf/learner/retuned/<name>/<learner>.yaml``, :func:`retune_commands`)."""
    exp = cfg.experiment
    name = exp.get("reading")
    if name is None:
        return []
    readings = OmegaConf.to_container(exp.get("readings") or {}, resolve=True)
    if name not in readings:
        raise ConfigError("experiment.reading", f"must be one of {', '.join(readings)}; "
                          f"got {name!r}")
    reading = readings[name] or {}
    learner = _learner_chosen(cfg, overrides)
    found = []
    for who in ("all", learner):
        found += _override_list(f"experiment.readings.{name}.{who}", reading.get(who))
    retuned = retuned_folder(name, reading)
    if retuned is not None:
        found.append(f"+learner/retuned/{retuned}@learner={learner}")
    return found


def _learner_chosen(cfg: DictConfig, overrides: list[str]) -> str:
    """The learner ``overrides`` choose (the last ``learner=``), else the config's."""
    chosen = [o.split("=", 1)[1] for o in overrides if o.startswith("learner=")]
    return chosen[-1] if chosen else str(cfg.learner.name)


def retuned_folder(name: str, reading: Any) -> str | None:
    """The folder of conf/learner/retuned that the reading ``name`` takes its values from
    (its ``retuned``), or None.

    Raises:
        ConfigError: ``retuned`` is not a name Hydra's override grammar takes for a
            config group (letters, digits and underscores: no dots).
    """
    retuned = (reading or {}).get("retuned")
    if retuned is not None and (not isinstance(retuned, str) or not retuned.isidentifier()):
        raise ConfigError(f"experiment.readings.{name}.retuned",
                          "must name a folder of conf/learner/retuned in letters, digits "
                          f"and underscores (e.g. scale_0_6); got {retuned!r}")
    return retuned


#: The learners a reading's retune tunes again, each with the tuner's one budget.
RETUNED_LEARNERS = ("hcnm", "hrlm", "cnm")


def retune_commands(cfg: DictConfig, name: str) -> list[list[str]]:
    """The tuner's command line (after ``python -m hcnm_lab.tune``) for each learner of
    :data:`RETUNED_LEARNERS` under the reading ``name`` of ``cfg.experiment.readings``
    (composed with ``+experiment=readings``), if it says ``retuned: <folder>``: the
    reading's overrides for that learner apply to every run of every trial, the journal
    is ``docs/tuning/readings/<folder>/<learner>.jsonl`` (resumed if there), and the
    chosen values go to ``conf/learner/retuned/<folder>/<learner>.yaml`` (validated:
    ``--validate``). Empty for a reading without ``retuned``.

    Raises:
        ConfigError: The reading's ``retuned`` is not a folder name (:func:`retuned_folder`).
    """
    readings = OmegaConf.to_container(cfg.experiment.readings, resolve=True)
    folder = retuned_folder(name, readings.get(name))
    if folder is None:
        return []
    out = []
    for learner in RETUNED_LEARNERS:
        ovs = [o for who in ("all", learner) for o in (readings[name].get(who) or [])]
        out.append([f"learner={learner}", *ovs, f"tune.dir=docs/tuning/readings/{folder}",
                    f"tune.write=conf/learner/retuned/{folder}", "--validate"])
    return out


def run_phases(cfg: DictConfig, job: dict[str, Any], job_overrides: list[str],
               run: Callable[..., Any], compose: Callable[[list[str]], DictConfig],
               state_dir: str | Path | None = None) -> list[Any]:
    """Run every phase in order; returns their results (:class:`hcnm_lab.app.RunResult`,
    each with its ``phase``).

    Args:
        cfg: The job's composed config (its ``experiment.phases`` say what to run).
        job: The job's tags; each phase adds ``phase``.
        job_overrides: The job's command-line overrides.
        run: Runs one composed config with a job and ``save_state``
            (:func:`hcnm_lab.app.run`).
        compose: Composes the app config with overrides.
        state_dir: Where phases hand the learner state on (default: a temporary folder).
    """
    results = []
    prev_state: str | None = None
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(state_dir or tmp)
        folder.mkdir(parents=True, exist_ok=True)
        for i, (name, overrides) in enumerate(phase_configs(cfg, job_overrides)):
            state = folder / f"phase{i}_{name.replace('/', '_')}_learner.json"
            extra = [f"learner.init_from={prev_state}"] if prev_state else []
            pcfg = compose([*overrides, *extra])
            OmegaConf.set_struct(pcfg, False)
            pcfg.experiment.phases = []  # a phase is a plain run
            pcfg.experiment.arms = {}
            if cfg.experiment.get("reading") is not None:  # logged as a param
                pcfg.experiment.reading = cfg.experiment.reading
            # of the job's experiment: logged under its name when no sweep made the
            # MLflow experiment (a single job, hydra.mode=RUN)
            pcfg.experiment.name = cfg.experiment.get("name")
            # the run writes its learner's final state where the next phase reads it
            results.append(run(pcfg, {**job, "phase": name}, save_state=str(state)))
            prev_state = str(state)
    return results
