"""``python -m hcnm_lab.tune learner=<name> [tune.<key>=value ...] [key=value ...]``: one
tuner, the same budget for every learner.

An Optuna study searches the learner's declared space (``conf/search/<learner>.yaml``, so
a plugin learner ships its own) with the budget and objective of ``conf/tune/default.yaml``:
the same number of trials, the same tuning seeds and the same scenes for every learner.
The objective is stated there once: the mean converged share over the scenes, convergence
time breaking ties. Seeds come from the tuning range only (:mod:`hcnm_lab.config.seedsets`), which
every reported number avoids.

- Each trial plays ``seeds.count`` runs per scene (``tracking=none``; a run stops at its
  converged round, which the objective does not look past) on ``jobs`` processes, and is
  pruned after a scene when it falls below the median of earlier trials there.
- The study's state is an Optuna journal, ``<tune.dir>/<learner>.jsonl``: run the same
  command again and it resumes where it stopped (a trial cut short is tried again; a
  record cut short as it was written, by a full disk or a kill, is set aside:
  :func:`mend_torn_tail`). A journal made with another setup (space, seeds, scenes,
  overrides, or the runs' config outside the searched keys: a default changed since,
  :func:`base_digest`) is refused.
- Every trial is an MLflow run, nested under one parent run per study, in the experiment
  ``tune`` of the usual store (``tracking.uri``; ``tracking=none`` logs nothing).
- The best values are written to ``<tune.write>/<learner>.yaml`` (default
  ``conf/learner/tuned``; null writes nothing), which ``conf/learner/<learner>.yaml`` merges: ``learner=<name>`` then runs the tuned
  values, and ``~learner/tuned@learner`` runs the untuned ones.

``--validate``: the best ``tune.validation.top`` trials and the enqueued starting
points are played again on other tuning seeds (``tune.validation.seeds``, every scene, no
pruning), and the written config is the one best there: the study's best objective is an
optimistic estimate (the best of many noisy trials), the validation's is not.

``search=<name>`` searches ``conf/search/<name>.yaml`` instead of the learner's own space,
with the same budget (journal ``<tune.dir>/<learner>-<name>.jsonl``): ``search=sensing``
tunes the sensing thresholds and ``search=orientation`` the error weights, for each
learner alike. A range at the top of a space
is for a key of ``learner``; one nested under group names is for that whole config key
(``subtasks: {d_near_static: {low: ..., high: ...}}`` is ``subtasks.d_near_static``). A
study over the keys of one group writes its chosen values to ``<search.write>/<learner>.yaml``
when its search config declares ``write`` (conf/search/sensing.yaml: conf/subtasks/tuned,
which the subtasks configs merge for the learner chosen; conf/search/orientation.yaml:
conf/orientation/tuned, which conf/orientation/eq5.yaml merges); without it, its choice is
reported (``--show``, MLflow) and nothing is written.

Other ``key=value`` overrides apply to every run of every trial (and are part of the
setup). Progress is one line per trial on stderr. ``--show`` prints the study's trials as a
Markdown table, best first, without running any.
"""

from __future__ import annotations

import json
import math
import os
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from hcnm_lab.core.errors import ConfigError, UserError, one_line_errors
from hcnm_lab.core.files import Bound, check_file
from hcnm_lab.tune_workers import ENV_WORKER

ROOT = Path(__file__).resolve().parent.parent
_MISSING = object()
#: A study's journal: about 3 kB a trial, so a 200-trial study is under 1 MB.
JOURNAL_BOUND = Bound(bytes=1 << 30)
#: The keys of one range in a search space (the rest of a space's mappings are groups).
RANGE_KEYS = frozenset({"low", "high", "log", "int"})


def objective(rows: list[dict[str, Any]]) -> float:
    """The study's objective over :func:`hcnm_lab.config.assemble.one_run` rows: mean over scenes
    of the converged share, minus mean(censored convergence time / limit) / (runs + 1),
    a tie-breaker worth less than one run of share (conf/tune/default.yaml)."""
    scenes = sorted({r["scene"] for r in rows})
    share = statistics.fmean(
        statistics.fmean(0.0 if math.isnan(r["converged_round"]) else 1.0
                         for r in rows if r["scene"] == sc) for sc in scenes)
    late = statistics.fmean(
        (r["time_limit_s"] if math.isnan(r["converged_round"]) else r["convergence_time_s"])
        / r["time_limit_s"] for r in rows)
    return share - late / (len(rows) + 1)


def scene_stats(rows: list[dict[str, Any]]) -> dict[str, float]:
    """Converged share and mean convergence time (converged runs) of one scene's rows."""
    conv = [r for r in rows if not math.isnan(r["converged_round"])]
    return {"converged_share": len(conv) / len(rows),
            "mean_convergence_time_s": (statistics.fmean(r["convergence_time_s"] for r in conv)
                                        if conv else math.nan)}


def suggest(trial: Any, space: dict[str, Any]) -> dict[str, Any]:
    """One value per key of ``space`` ({key: {low, high, log?, int?}})."""
    out = {}
    for key, spec in space.items():
        low, high, log = spec["low"], spec["high"], bool(spec.get("log", False))
        if spec.get("int", False):
            out[key] = trial.suggest_int(key, int(low), int(high), log=log)
        else:
            out[key] = trial.suggest_float(key, float(low), float(high), log=log)
    return out


def _flat(d: dict[str, Any], is_group: Any, prefix: str = "") -> dict[str, Any]:
    """``d`` with the mappings ``is_group`` says are groups flattened into dotted keys."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        if is_group(v):
            out.update(_flat(v, is_group, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def flat_space(space: Any) -> Any:
    """A declared space with its nested groups as dotted keys: a mapping that holds
    none of :data:`RANGE_KEYS` is a group."""
    if not isinstance(space, dict):
        return space
    return _flat(space, lambda v: isinstance(v, dict) and bool(v) and not set(v) & RANGE_KEYS)


def flat_point(point: dict[str, Any]) -> dict[str, Any]:
    """A starting point with its nested groups as dotted keys."""
    return _flat(point, lambda v: isinstance(v, dict))


def config_key(key: str) -> str:
    """The config key a search-space key sets: a key with a dot is a whole config key,
    a plain one a key of ``learner``."""
    return key if "." in key else f"learner.{key}"


def learner_keys_only(space: dict[str, Any]) -> bool:
    """Every key of ``space`` is the learner's (its best values can be written to the
    learner's tuned config)."""
    return all(config_key(k).startswith("learner.") for k in space)


def written_to(space: dict[str, Any], tune_write: Any, search_write: Any) -> tuple[Any, str] | None:
    """Where a study writes its chosen values and the config group they are keys of:
    ``tune.write`` for a space of learner keys (merged by conf/learner/<learner>.yaml),
    ``search.write`` for the keys of one other group (merged by that group's configs), or
    None for a study that writes nothing; one-line error for keys of several groups."""
    if learner_keys_only(space):
        return tune_write, "learner"
    if not search_write:
        return None
    groups = sorted({config_key(k).split(".")[0] for k in space})
    if len(groups) != 1:
        raise ConfigError("search.write", "writes the keys of one config group; the "
                          f"space sets keys of {', '.join(groups)}")
    return search_write, groups[0]


#: Top-level keys that are not a trial's run config (the tuner's own blocks, where runs
#: are logged, and what each run sets: its seed and scene).
_NOT_BASE = ("tune", "search", "tracking", "hydra", "seed", "env", "resume", "experiment")


def _values(trial: Any) -> str:
    """A trial's values, as one comparable string."""
    return json.dumps(trial.params, sort_keys=True)


def base_digest(cfg: Any, space: dict[str, Any]) -> str:
    """A digest of what every run of every trial shares: the composed config without the
    tuner's blocks, the seed, the scene and the searched keys. A study's trials compare
    only while it stays the same; a default changed since the study began (a learner's
    sensing thresholds, a sim setting) changes it, and the study's values written back to
    its own tuned config do not."""
    import hashlib

    body = OmegaConf.to_container(cfg, resolve=True)
    body = {k: v for k, v in body.items() if k not in _NOT_BASE}
    for key in space:
        *parents, leaf = config_key(key).split(".")
        node = body
        for part in parents:
            node = node.get(part, {}) if isinstance(node, dict) else {}
        if isinstance(node, dict):
            node.pop(leaf, None)
    text = json.dumps(body, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def override(key: str, value: Any) -> str:
    """The run override that sets search-space ``key``."""
    return f"{config_key(key)}={value}"


def check_space(space: Any, enqueue: Any, name: str, cfg: Any = None) -> dict[str, Any]:
    """The declared space (``conf/search/<name>.yaml``) as a plain dict; one-line errors
    for a malformed one, or for a key that ``cfg`` (the composed config) does not have."""
    where = f"conf/search/{name}.yaml"
    if not isinstance(space, dict) or not space:
        raise ConfigError("search.space", f"{where} must map learner keys to ranges")
    for key, spec in space.items():
        _check_range(key, spec, where, cfg)
    for i, point in enumerate(enqueue or []):
        if set(point) != set(space):
            raise ConfigError(f"search.enqueue[{i}]", f"must set exactly {sorted(space)}")
    return space


def _check_range(key: str, spec: Any, where: str, cfg: Any) -> None:
    """One key of the space: a key of ``cfg`` (if given), and a range of low < high (0 <
    low for log) with no keys but :data:`RANGE_KEYS`."""
    full = config_key(key)
    if cfg is not None and OmegaConf.select(cfg, full, default=_MISSING) is _MISSING:
        raise ConfigError(f"search.space.{key}", f"{full} is not a config key ({where})")
    if not isinstance(spec, dict) or not {"low", "high"} <= set(spec):
        raise ConfigError(f"search.space.{key}", "needs low and high (and log, int)")
    extra = set(spec) - RANGE_KEYS
    if extra:
        raise ConfigError(f"search.space.{key}.{sorted(extra)[0]}",
                          "unknown; known: low, high, log, int")
    if not spec["low"] < spec["high"] or (spec.get("log") and spec["low"] <= 0):
        raise ConfigError(f"search.space.{key}",
                          f"need 0 < low < high for log, low < high otherwise; got {spec}")


class Study:
    """One learner's tuning study: its setup, journal, MLflow parent run and trials.

    Args:
        learner: The learner's config option (``learner=<name>``).
        tune: The ``tune`` block (conf/tune/default.yaml with overrides).
        space: The learner's search space; ``enqueue`` its starting points.
        overrides: Overrides for every run of every trial.
        uri: The MLflow store for the trial records, or None to log nothing.
    """

    def __init__(self, learner: str, tune: dict[str, Any], space: dict[str, Any],
                 enqueue: list[dict[str, Any]], overrides: list[str], uri: str | None,
                 search: str | None = None, write: str | None = None,
                 base: str | None = None):
        self.learner, self.tune, self.space = learner, tune, space
        #: (folder, config group) the chosen values are written to (None: nowhere).
        self.written = written_to(space, tune["write"], write)
        #: The search space's name (conf/search/<name>.yaml): the learner's own by default.
        self.search = search or learner
        self.enqueue, self.overrides, self.uri = enqueue, overrides, uri
        first, count = int(tune["seeds"]["first"]), int(tune["seeds"]["count"])
        self.seeds = list(range(first, first + count))
        self.scenes = list(tune["scenes"])
        self.setup = {"learner": learner, "space": space, "scenes": self.scenes,
                      "seeds": [first, count], "overrides": overrides,
                      "sampler": tune["sampler"], "pruner": tune["pruner"]}
        if base is not None:  # :func:`base_digest` of the runs' config
            self.setup["base"] = base
        self.name = learner if self.search == learner else f"{learner}-{self.search}"
        self.path = _path(tune["dir"]) / f"{self.name}.jsonl"
        self.mlflow = None
        #: This process's number among ``tune.workers`` (None: the tuner itself).
        self.worker: int | None = None

    # -- Optuna ---------------------------------------------------------------------------
    def _storage(self) -> Any:
        """The study's Optuna journal storage (Optuna quiet but for warnings)."""
        import optuna
        from optuna.storages import JournalStorage
        from optuna.storages.journal import JournalFileBackend

        optuna.logging.set_verbosity(optuna.logging.WARNING)
        return JournalStorage(JournalFileBackend(str(self.path)))

    def open(self) -> Any:
        """The Optuna study from its journal (created, or resumed if its setup matches)."""
        import optuna

        self.path.parent.mkdir(parents=True, exist_ok=True)
        if self.path.exists() or self.path.is_symlink():  # Optuna reads it whole, line by line
            check_file(self.path, "tune.dir", "tuning journal", JOURNAL_BOUND)
        torn = mend_torn_tail(self.path)
        if torn:
            print(f"tune: the journal's last record was cut short (a full disk or a kill "
                  f"while it was written); its {torn} bytes are kept in "
                  f"{_torn_path(self.path)} and the study resumes from the records before it",
                  file=sys.stderr)
        study = self._load_or_create(self._storage())
        stored = study.user_attrs.get("setup")
        if stored is None:
            study.set_user_attr("setup", json.loads(json.dumps(self.setup)))
            for point in self.enqueue:
                study.enqueue_trial(point)
        else:
            self._check_setup(stored)
        # Trials a killed session left running are failed and tried again, same values
        # (no worker runs now: they are started after this, and all end before the next).
        # A trial that was replaying values counted already is not tried again (see
        # budget).
        played = {_values(t) for t in self._counted(study)}
        for t in study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)):
            study.tell(t.number, state=optuna.trial.TrialState.FAIL)
            if _values(t) in played:
                print(f"tune: trial {t.number} was cut short; its values are those of a "
                      "trial done, so it is not tried again", file=sys.stderr)
                continue
            study.enqueue_trial(t.params)
            print(f"tune: trial {t.number} was cut short; trying its values again",
                  file=sys.stderr)
        return study

    def join(self) -> Any:
        """The study as a worker of ``tune.workers`` opens it: the journal the tuner made
        (set up, its cut-short trials already retried), shared with the other workers."""
        study = self._load_or_create(self._storage(), create=False)
        self._check_setup(study.user_attrs.get("setup"))
        return study

    def _load_or_create(self, storage: Any, create: bool = True) -> Any:
        import optuna

        pp = self.tune["pruner"]
        if pp["name"] == "median":
            pruner = optuna.pruners.MedianPruner(n_startup_trials=int(pp["startup_trials"]),
                                                 n_warmup_steps=int(pp["warmup_scenes"]))
        elif pp["name"] == "none":
            pruner = optuna.pruners.NopPruner()
        else:
            raise ConfigError("tune.pruner.name", f"must be median or none; got {pp['name']!r}")
        if self.name in optuna.get_all_study_names(storage) or not create:
            # loaded, not created again: Optuna's create_study(load_if_exists=True) appends
            # a create record to the journal even when it finds the study
            study = optuna.load_study(study_name=self.name, storage=storage, pruner=pruner)
            asked = [t for t in study.get_trials(deepcopy=False)
                     if t.state.name != "WAITING"]
            study.sampler = self._sampler(len(asked))
            return study
        return optuna.create_study(study_name=self.name, storage=storage,
                                   sampler=self._sampler(0), pruner=pruner,
                                   direction="maximize")

    def _sampler(self, asked: int) -> Any:
        """The study's sampler, for a session that finds ``asked`` trials in the journal.

        Worker k of ``tune.workers`` samples from seed + k: with one seed, every worker
        drew the same values (trials 2 and 3, 4 and 5 alike in a first try). Trials
        running elsewhere TPE takes as if they scored the worst so far (Optuna 5's
        constant liar, on by default), so it does not suggest the same region again.

        A seeded sampler starts its random draws anew in every process, so a session
        resuming a study drew again the values the first session had drawn (a resumed PPO
        study played trials 1-3's values as trials 6-8). A session that finds trials
        already asked samples from a seed drawn from the seed, the worker and that count:
        the same for the same journal, new for every resumption. A new study (nothing
        asked yet; the starting points are only enqueued) keeps seed + k, as every study
        so far began.
        """
        import numpy as np
        import optuna

        sp = self.tune["sampler"]
        seed = int(sp["seed"]) + (self.worker or 0)
        if asked:
            seed = int(np.random.SeedSequence([seed, asked]).generate_state(1)[0])
        if sp["name"] == "tpe":
            return optuna.samplers.TPESampler(seed=seed, multivariate=True,
                                              n_startup_trials=int(sp["startup_trials"]))
        if sp["name"] == "random":
            return optuna.samplers.RandomSampler(seed=seed)
        raise ConfigError("tune.sampler.name", f"must be tpe or random; got {sp['name']!r}")

    def load(self) -> Any:
        """The study from its journal, read only (``--show`` writes nothing to it)."""
        import optuna

        study = optuna.load_study(study_name=self.name, storage=self._storage())
        self._check_setup(study.user_attrs.get("setup"))
        return study

    def _check_setup(self, stored: Any) -> None:
        if stored is None:
            return
        mine = json.loads(json.dumps(self.setup))
        if "base" not in stored and "base" in mine:  # a journal from before the digest
            print(f"tune: {self.name}: {self.path} does not record its runs' base config "
                  "(made before the tuner kept it): a default changed since cannot be "
                  "detected", file=sys.stderr)
            mine.pop("base")
        if stored != mine:
            why = _diff(stored, mine)
            if "base" in why:
                why += (" (the runs' config outside the searched keys: a default changed "
                        "since the study began)")
            raise UserError(f"tune: {self.path} holds a study with another setup "
                            f"({why}); use another tune.dir or remove it")

    def budget(self, study: Any) -> list[Any]:
        """The trials that count against the budget, in order, at most ``tune.trials``:
        completed, pruned, and failed on a value the learner cannot take; not those a
        killed session cut short (tried again), nor a replay of values an earlier counted
        trial played (a resumed session drew them again before :meth:`_sampler` said
        otherwise: they tell the study nothing new). Trials past the budget (a journal run
        with a larger one) are kept in the journal but choose nothing: TPE is seeded and
        sequential, so the first N trials of a longer study are a study of N trials."""
        return self._counted(study)[: int(self.tune["trials"])]

    @staticmethod
    def _counted(study: Any) -> list[Any]:
        """Every trial that counts (:meth:`budget`, without its cut at ``tune.trials``)."""
        counted, seen = [], set()
        for t in study.get_trials(deepcopy=False):
            if not (t.state.name in ("COMPLETE", "PRUNED")
                    or (t.state.name == "FAIL" and "error" in t.user_attrs)):
                continue
            values = _values(t)
            if values not in seen:  # else a replay of values counted already
                seen.add(values)
                counted.append(t)
        return counted

    def budget_used(self, study: Any) -> int:
        """How many trials of the budget are done."""
        return len(self.budget(study))

    def budget_claimed(self, study: Any) -> int:
        """The trials done and those running (in this worker or another)."""
        running = study.get_trials(deepcopy=False, states=(_state("RUNNING"),))
        return self.budget_used(study) + len(running)

    def best(self, study: Any) -> Any:
        """The best completed trial within the budget.

        Raises:
            ValueError: None completed yet.
        """
        done = [t for t in self.budget(study) if t.state.name == "COMPLETE"]
        if not done:
            raise ValueError("no complete trial")
        return max(done, key=lambda t: (t.value, -t.number))

    # -- MLflow ---------------------------------------------------------------------------
    def open_mlflow(self, study: Any) -> None:
        """The study's parent run in experiment ``tune`` (reused when resuming)."""
        if self.uri is None:
            return
        from hcnm_lab.tracking.store import base_tags, clip_tags, open_experiment

        c, exp = open_experiment(self.uri, "tune")
        run_id = study.user_attrs.get("mlflow_parent")
        if run_id is not None and not self._parent_alive(c, run_id):
            print(f"tune: {self.name}: the study's MLflow parent run {run_id} is not in "
                  f"{self.uri} (or deleted); a new parent run records the trials from here",
                  file=sys.stderr)
            run_id = None
        if run_id is None:
            tags = clip_tags({**base_tags(), "learner": self.learner, "kind": "tune-study",
                              "search": self.search, "mlflow.runName": f"tune-{self.name}",
                              "journal": str(self.path)})
            run = c.create_run(exp, tags=tags)
            run_id = run.info.run_id
            study.set_user_attr("mlflow_parent", run_id)
            c.log_param(run_id, "setup", json.dumps(self.setup)[:6000])
        else:
            c.update_run(run_id, "RUNNING")
        self.mlflow = (c, exp, run_id)

    def attach_mlflow(self, study: Any) -> None:
        """A worker's trials go under the parent run the tuner made (:meth:`open_mlflow`)."""
        run_id = study.user_attrs.get("mlflow_parent")
        if self.uri is None or run_id is None:
            return
        from hcnm_lab.tracking.store import open_experiment

        c, exp = open_experiment(self.uri, "tune")
        self.mlflow = (c, exp, run_id)

    @staticmethod
    def _parent_alive(c: Any, run_id: str) -> bool:
        """The parent run is in this store and not deleted (a journal resumed beside
        another store, a new session's, holds the id of a run that store lacks)."""
        from mlflow.exceptions import MlflowException

        try:
            return c.get_run(run_id).info.lifecycle_stage != "deleted"
        except MlflowException as e:
            if e.error_code != "RESOURCE_DOES_NOT_EXIST":
                raise
            return False

    def log_trial(self, number: int, params: dict[str, Any], state: str, value: float,
                  per_scene: dict[str, dict[str, float]], wall_s: float) -> None:
        """One trial as a nested MLflow run."""
        if self.mlflow is None:
            return
        from mlflow.entities import Metric, Param

        c, exp, parent = self.mlflow
        tags = {"mlflow.parentRunId": parent, "learner": self.learner, "kind": "tune-trial",
                "state": state, "search": self.search,
                "mlflow.runName": f"{self.name}-trial-{number}"}
        if self.worker is not None:
            tags["worker"] = str(self.worker)
        run = c.create_run(exp, tags=tags)
        now = int(time.time() * 1000)
        metrics = {"objective": value, "wall_s": wall_s}
        for sc, st in per_scene.items():
            for k, v in st.items():
                metrics[f"{sc}/{k}"] = v
        c.log_batch(run.info.run_id,
                    metrics=[Metric(k, float(v), now, 0) for k, v in metrics.items()
                             if not math.isnan(v)],
                    params=[Param(k, str(v)) for k, v in
                            {**params, "trial": number}.items()])
        c.set_terminated(run.info.run_id, "FINISHED" if state != "FAIL" else "FAILED")

    def close_mlflow(self, study: Any, status: str) -> None:
        if self.mlflow is None:
            return
        c, _, parent = self.mlflow
        try:
            best = self.best(study)
            c.log_metric(parent, "best_objective", float(best.value))
            c.set_tag(parent, "best_trial", str(best.number))
        except ValueError:  # no completed trial yet
            pass
        c.set_terminated(parent, status)

    # -- trials ---------------------------------------------------------------------------
    def run_trial(self, study: Any, trial: Any, pool: ProcessPoolExecutor) -> None:
        """Evaluate one trial scene by scene, reporting after each scene for the pruner."""
        import optuna

        t0 = time.perf_counter()
        params = suggest(trial, self.space)
        ovs = [*self.overrides, *(override(k, v) for k, v in params.items())]
        state, rows, per_scene = self._play(trial, ovs, pool)
        value = objective(rows) if rows else math.nan
        trial.set_user_attr("scenes", per_scene)
        if state == "COMPLETE":
            study.tell(trial, value)
        else:
            study.tell(trial, state=getattr(optuna.trial.TrialState, state))
        wall = time.perf_counter() - t0
        self.log_trial(trial.number, params, state, value, per_scene, wall)
        shares = " ".join(f"{sc} {st['converged_share']:.2f}" for sc, st in per_scene.items())
        on = "" if self.worker is None else f" on worker {self.worker}"
        print(f"tune: {self.name} trial {trial.number}{on} {state.lower()} "
              f"objective={value:.4f} ({shares}) in {wall:.0f} s; {self.describe_best(study)}",
              file=sys.stderr, flush=True)

    def _play(self, trial: Any, ovs: list[str], pool: ProcessPoolExecutor
              ) -> tuple[str, list[dict[str, Any]], dict[str, dict[str, float]]]:
        """Play a trial's runs with overrides ``ovs`` scene by scene, reporting the
        objective after each for the pruner: (its state, the runs' rows so far, the
        per-scene stats). A value the learner cannot take fails the trial."""
        from hcnm_lab.config.assemble import one_run

        rows: list[dict[str, Any]] = []
        per_scene: dict[str, dict[str, float]] = {}
        state = "COMPLETE"
        try:
            for step, sc in enumerate(self.scenes):
                futs = [pool.submit(one_run, sc, self.learner, sd, ovs, True)
                        for sd in self.seeds]
                got = [f.result() for f in futs]
                rows += got
                per_scene[sc] = scene_stats(got)
                trial.report(objective(rows), step)
                if step + 1 < len(self.scenes) and trial.should_prune():
                    state = "PRUNED"
                    break
        except UserError as e:  # a value the learner cannot take: this trial fails
            state = "FAIL"
            trial.set_user_attr("error", str(e))
        return state, rows, per_scene

    def validate(self, study: Any, pool: ProcessPoolExecutor) -> dict[str, Any]:
        """Play the best ``validation.top`` complete trials and the enqueued starting
        points again on the validation seeds; store and return {trial: objective and
        per-scene stats} (a study user attribute, so it is kept with the journal)."""
        from hcnm_lab.config.seedsets import check_tuning_seeds

        val = self.tune["validation"]
        first, count = int(val["seeds"]["first"]), int(val["seeds"]["count"])
        seeds = list(range(first, first + count))
        check_tuning_seeds(seeds, "tune.validation")
        if set(seeds) & set(self.seeds):
            raise ConfigError("tune.validation.seeds", "must not overlap tune.seeds")
        out = dict(study.user_attrs.get("validation", {}))
        for t in self._to_validate(study, int(val["top"])):
            key = str(t.number)
            if key in out and out[key].get("seeds") == [first, count]:
                continue
            t0 = time.perf_counter()
            value, per = self._replayed(t, seeds, pool)
            out[key] = {"objective": value, "scenes": per, "seeds": [first, count]}
            study.set_user_attr("validation", out)
            shares = " ".join(f"{sc} {st['converged_share']:.2f}" for sc, st in per.items())
            print(f"tune: {self.name} validation of trial {t.number} (study objective "
                  f"{t.value:.4f}): {out[key]['objective']:.4f} ({shares}) in "
                  f"{time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
        return out

    def _to_validate(self, study: Any, top: int) -> list[Any]:
        """The best ``top`` complete trials of the budget, then the enqueued starting
        points among the complete ones, each once."""
        done = [t for t in self.budget(study) if t.state.name == "COMPLETE"]
        done.sort(key=lambda t: (-t.value, t.number))
        starts = [t for t in done if t.number < len(self.enqueue)]
        return list({t.number: t for t in [*done[:top], *starts]}.values())

    def _replayed(self, trial: Any, seeds: list[int], pool: ProcessPoolExecutor
                  ) -> tuple[float, dict[str, dict[str, float]]]:
        """A finished trial's values played again in every scene on ``seeds``: the
        objective and the per-scene stats."""
        from hcnm_lab.config.assemble import one_run

        ovs = [*self.overrides, *(override(k, v) for k, v in trial.params.items())]
        futs = [pool.submit(one_run, sc, self.learner, sd, ovs, True)
                for sc in self.scenes for sd in seeds]
        rows = [f.result() for f in futs]
        per = {sc: scene_stats([r for r in rows if r["scene"] == sc]) for sc in self.scenes}
        return objective(rows), per

    def chosen(self, study: Any) -> tuple[Any, str, dict[str, Any]]:
        """The trial to write, with how it was chosen and its per-scene stats.

        Validated: the reference is the first enqueued point (the paper's reading, as
        conf/search/<learner>.yaml declares it); a validated trial replaces it only when
        its converged share on the validation seeds is higher by a Newcombe 95% interval
        above 0 (literal first: depart only where seeds that chose nothing say so), and
        among several such the best validation objective wins. Not validated: the
        study's best.
        """
        from hcnm_lab.report.stats import newcombe_difference

        numbers = {str(t.number) for t in self.budget(study)}
        val = {k: v for k, v in study.user_attrs.get("validation", {}).items()
               if k in numbers}
        if val and "0" in val:
            ref = val["0"]
            n_ref = ref["seeds"][1]

            def wins(rec: dict[str, Any]) -> tuple[int, int]:
                n = rec["seeds"][1]
                return (round(sum(st["converged_share"] * n for st in rec["scenes"].values())),
                        n * len(rec["scenes"]))

            k0, n0 = wins(ref)
            better = []
            for number, rec in val.items():
                k, n = wins(rec)
                d = newcombe_difference(k, n, k0, n0)
                if number != "0" and d.lo > 0:
                    better.append((rec["objective"], -int(number), number, d))
            if better:
                _, _, number, d = max(better)
                rec = val[number]
                how = (f"better than the reference (trial 0) on validation seeds "
                       f"{rec['seeds'][0]}-{rec['seeds'][0] + n_ref - 1}: converged share "
                       f"+{d.est:.3f} [{d.lo:.3f}, {d.hi:.3f}] (Newcombe 95%)")
                return study.trials[int(number)], how, rec["scenes"]
            a = ref["seeds"][0]
            how = (f"the reference (trial 0): none of the {len(val) - 1} other trials "
                   f"validated on seeds {a}-{a + n_ref - 1} converged more often by a "
                   "Newcombe 95% interval above 0")
            return study.trials[0], how, ref["scenes"]
        best = self.best(study)
        return (best, f"the best of the study (objective {best.value:.4f})",
                best.user_attrs.get("scenes", {}))

    def describe_chosen(self, study: Any) -> str:
        """The chosen trial (:meth:`chosen`) as one line, for a study that writes no
        config: its values as overrides, and how it was chosen."""
        try:
            best, how, _ = self.chosen(study)
        except ValueError:
            return f"tune: {self.name}: no complete trial yet"
        values = " ".join(override(k, f"{v:.4g}" if isinstance(v, float) else v)
                          for k, v in best.params.items())
        return (f"tune: {self.name}: chosen trial {best.number}, {how}: {values} (not "
                "written: the space sets keys outside learner and its search config "
                "declares no write)")

    def describe_best(self, study: Any) -> str:
        try:
            b = self.best(study)
            return f"best trial {b.number} ({b.value:.4f})"
        except ValueError:
            return "no complete trial yet"

    def write_best(self, study: Any) -> Path | None:
        """Write the chosen trial's values as ``<folder>/<learner>.yaml``, keys of their
        group (:func:`written_to`); None when nothing is written."""
        if self.written is None:  # no place declared: reported, not written
            return None
        where, group = self.written
        prefix = f"{group}."
        try:
            best, how, scenes = self.chosen(study)
        except ValueError:
            return None
        path = _path(where) / f"{self.learner}.yaml"
        path.parent.mkdir(parents=True, exist_ok=True)
        search = "" if self.search == self.learner else f" search={self.search}"
        lines = [
            f"# Written by python -m hcnm_lab.tune learner={self.learner}{search}: trial "
            f"{best.number} of {self.budget_used(study)}, {how}; study objective "
            f"{best.value:.4f} on seeds {self.seeds[0]}-{self.seeds[-1]}.",
            "# Converged share there: " + ", ".join(f"{sc} {st['converged_share']:.2f}"
                                                      for sc, st in scenes.items()) + ".",
            f"# Journal: {self.tune['dir']}/{self.name}.jsonl; setup and every trial in "
            "docs/tuning.md and MLflow (experiment tune). Do not edit: run the tuner.",
        ]
        if self.overrides:
            lines.append(f"# Overrides for every run: {' '.join(self.overrides)}")
        values = OmegaConf.create()
        for k, v in best.params.items():
            OmegaConf.update(values, config_key(k).removeprefix(prefix), v)
        path.write_text("\n".join(lines) + "\n" + OmegaConf.to_yaml(values))
        return path


def _torn_path(journal: Path) -> Path:
    return journal.with_name(journal.name + ".torn")


def mend_torn_tail(journal: Path) -> int:
    """Cut an incomplete last record (bytes after the last newline) off an Optuna
    journal, appending them to ``<journal>.torn``; the number of bytes cut (0 if the
    journal ends whole or does not exist).

    Optuna's journal skips such a record when it reads, but its next append lands right
    after it: the two make one line it cannot decode, the trial that follows fails inside
    Optuna, and no later session can read the journal. A full disk or a kill while a
    record is written leaves one.

    Raises:
        UserError: The torn bytes cannot be kept (the disk is still full); the journal
            is left as it was.
    """
    if not journal.is_file():
        return 0
    data = journal.read_bytes()  # a study's journal: a few MB at most
    end = data.rfind(b"\n") + 1  # where the whole records end
    torn = data[end:]
    if not torn:
        return 0
    try:
        with open(_torn_path(journal), "ab") as side:
            side.write(torn)
            side.flush()
            os.fsync(side.fileno())
    except OSError as e:
        raise UserError(f"{journal}: its last record was cut short and cannot be set "
                        f"aside in {_torn_path(journal)} ({e.strerror or e}); free "
                        "some space and run again") from None
    os.truncate(journal, end)
    return len(torn)


def trials_markdown(study: Any, space: dict[str, Any], budget: set[int],
                    validation: dict[str, Any], top: int | None = None) -> str:
    """The study's finished trials as a Markdown table, best first (pruned and failed
    ones last): values, per-scene converged shares, the objective, the validation
    objective where validated, and whether the trial is within the budget."""
    trials = [t for t in study.get_trials(deepcopy=False)
              if t.state.name in ("COMPLETE", "PRUNED")]
    trials.sort(key=lambda t: (t.state.name != "COMPLETE",
                               -(t.value if t.value is not None else -math.inf)))
    scenes = list(dict.fromkeys(sc for t in trials for sc in t.user_attrs.get("scenes", {})))
    head = ["trial", *space, *scenes, "objective", "validation", "state"]
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    counted = {_values(t): t.number for t in study.get_trials(deepcopy=False)
               if t.number in budget}
    lines += [_trial_row(t, space, scenes, budget, validation, counted)
              for t in trials[:top]]
    return "\n".join(lines)


def _trial_row(t: Any, space: dict[str, Any], scenes: list[str], budget: set[int],
               validation: dict[str, Any], counted: dict[str, int]) -> str:
    """One trial's row of :func:`trials_markdown` (``counted``: the values of the trials
    in the budget -> their numbers)."""
    sc = t.user_attrs.get("scenes", {})
    vals = [f"{t.params[k]:.4g}" if isinstance(t.params.get(k), float)
            else str(t.params.get(k, "")) for k in space]
    shares = [f"{sc[s]['converged_share']:.2f}" if s in sc else "" for s in scenes]
    obj = f"{t.value:.4f}" if t.value is not None else ""
    v = validation.get(str(t.number))
    state = t.state.name.lower()
    if t.number not in budget:
        replays = counted.get(_values(t))
        state += (", past the budget" if replays is None else
                  f", a replay of trial {replays} (not counted)")
    return "| " + " | ".join([str(t.number), *vals, *shares, obj,
                              f"{v['objective']:.4f}" if v else "", state]) + " |"


def _diff(a: dict[str, Any], b: dict[str, Any]) -> str:
    keys = [k for k in sorted(set(a) | set(b)) if json.dumps(a.get(k)) != json.dumps(b.get(k))]
    return "differs in " + ", ".join(keys)


def _work(argv: list[str]) -> int:
    """One worker of ``tune.workers``: trials of the shared study, one after another,
    until the budget is claimed (by this worker and the others)."""
    study_, tune, _ = _study(argv)
    study_.worker = int(os.environ.get(ENV_WORKER, "0"))
    study = study_.join()
    study_.attach_mlflow(study)
    with ProcessPoolExecutor(tune["jobs"]) as pool:
        while study_.budget_claimed(study) < tune["trials"]:
            study_.run_trial(study, study.ask(), pool)
    return 0


def launch_workers(study_: Study, argv: list[str], workers: int) -> None:
    """Run ``workers`` workers (:func:`_work`) at once, as the jobs of one Hydra multirun
    (``python -m hcnm_lab.tune_workers``) on the launcher the command line names
    (:data:`LAUNCH_PREFIXES`; joblib by default), each sharing the study through its
    journal; returns when all have ended.

    Raises:
        UserError: A worker, or the launch, failed (one line; the journal keeps every
            trial that finished).
    """
    import subprocess

    launch = [a for a in argv if a.startswith(LAUNCH_PREFIXES)]
    own = [a for a in argv if not a.startswith(LAUNCH_PREFIXES)]
    quoted = ",".join("'" + a.replace("\\", "\\\\").replace("'", "\\'") + "'" for a in own)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    cmd = [sys.executable, "-m", "hcnm_lab.tune_workers", "-m", f"worker=range({workers})",
           f"argv=[{quoted}]", f"hydra.sweep.dir={study_.path.parent / 'workers' / stamp}",
           *launch]
    where = " ".join(launch) or "hydra/launcher=joblib"
    print(f"tune: {study_.name}: {workers} workers share the study ({where})",
          file=sys.stderr, flush=True)
    code = subprocess.call(cmd)
    if code != 0:
        raise UserError(f"tune: {study_.name}: the workers' sweep failed (exit {code}); "
                        "the journal keeps every trial that finished: run the same command "
                        "to resume")


def _state(name: str) -> Any:
    import optuna

    return getattr(optuna.trial.TrialState, name)


def _path(p: str) -> Path:
    path = Path(p)
    return path if path.is_absolute() else ROOT / path


#: Command-line arguments that choose and set the launcher of ``tune.workers``.
LAUNCH_PREFIXES = ("hydra/launcher=", "hydra.launcher.", "+hydra.launcher.",
                   "++hydra.launcher.")


#: Run keys the tuner sets itself -> what to set instead.
_TUNERS_OWN = {"seed": "tune.seeds", "env": "tune.scenes",
               "tracking": "tracking.uri for where the trials go, or tracking.name=none"}


def parse(argv: list[str]) -> tuple[str, str | None, list[str], list[str]]:
    """(learner, search space name or None, the tuner's overrides, run overrides) from the
    command line: ``search=<name>``, ``tune.*``, ``search.*``, ``tracking.*`` (where the
    trial records go) and the launcher's (:data:`LAUNCH_PREFIXES`) are the tuner's; the
    rest apply to every run and are part of the study's setup."""
    learner = search = None
    mine, runs = [], []
    for a in argv:
        if a.startswith(LAUNCH_PREFIXES):
            continue  # the workers' launcher (launch_workers), not a run's config
        if a.startswith("learner="):
            learner = a.split("=", 1)[1]
        elif a.startswith("search="):
            search = a.split("=", 1)[1]
        elif a.startswith(("tune.", "search.", "tracking.")):  # the tuner's own settings
            mine.append(a)
        elif a.split("=", 1)[0] in _TUNERS_OWN:
            key = a.split("=", 1)[0]
            raise UserError(f"tune: {key} is the tuner's to set; remove it (or set "
                            f"{_TUNERS_OWN[key]})")
        else:
            runs.append(a)
    if not learner:
        raise UserError("tune: say which learner to tune: python -m hcnm_lab.tune learner=hcnm")
    return learner, search, mine, runs


@one_line_errors
def main(argv: list[str] | None = None) -> int:
    """Command line: see the module docstring."""
    argv = sys.argv[1:] if argv is None else argv
    if any(a in ("-h", "--help") for a in argv):
        print(__doc__)
        return 0
    try:
        return _command(argv)
    except KeyboardInterrupt:
        print("tune: interrupted; run the same command to resume", file=sys.stderr)
        return 130
    except BrokenProcessPool:  # a worker killed (the kernel's OOM killer, say)
        print("error: tune: a process running the study's trials died (killed, or out of "
              "memory); the journal keeps every trial finished before it: run the same "
              "command to resume (the trial it ran is tried again)", file=sys.stderr)
        return 1
    except OSError as e:  # a full disk, say, while the journal or a trial's run is written
        from hcnm_lab.core.errors import os_line

        print(f"error: tune: {os_line(e, 'a file could not be written')}; the journal "
              "keeps every trial finished before it: run the same command to resume",
              file=sys.stderr)
        return 1


def _command(argv: list[str]) -> int:
    """What the command line asks: one worker of ``tune.workers`` (``--worker``), else
    the study (``--show``: its table only; ``--validate``: validated at the end)."""
    show, check = "--show" in argv, "--validate" in argv
    if "--worker" in argv:  # one of tune.workers, started by launch_workers
        return _work([a for a in argv if a != "--worker"])
    return _main([a for a in argv if a not in ("--show", "--validate")], show, check)


def _study(argv: list[str]) -> tuple[Study, dict[str, Any], Any]:
    """The study the command line describes, checked: (study, the ``tune`` block, the
    search space)."""
    from hcnm_lab.config.assemble import check_configs
    from hcnm_lab.config.seedsets import check_tuning_seeds
    from hcnm_lab.tracking.store import resolve_uri

    learner, search, mine, runs = parse(argv)
    name = search or learner
    cfg = _study_config(learner, search, mine, runs)
    tune = OmegaConf.to_container(cfg.tune, resolve=True)
    searched = OmegaConf.to_container(cfg.search, resolve=True)
    enqueue = [flat_point(p) if isinstance(p, dict) else p
               for p in searched.get("enqueue") or []]
    space = check_space(flat_space(searched.get("space")), enqueue, name, cfg)
    _check_counts(tune)
    study_ = Study(learner, tune, space, enqueue, runs,
                   None if cfg.tracking.name == "none" else resolve_uri(cfg.tracking.uri),
                   search, searched.get("write"), base_digest(cfg, space))
    check_tuning_seeds(study_.seeds)
    try:
        check_configs(study_.scenes, [learner], runs)
    except UserError as e:
        raise UserError(f"tune: {e}") from None
    return study_, tune, space


def _study_config(learner: str, search: str | None, mine: list[str], runs: list[str]
                  ) -> DictConfig:
    """The composed config of the study: the learner's, with the tuner's ``tune`` block
    and the search space; one line for a search space that is not there, or for what
    else Hydra cannot compose."""
    from hydra.errors import HydraException, MissingConfigException

    from hcnm_lab.config.composition import compose

    name = search or learner
    try:
        return compose([f"learner={learner}", "+tune=default", f"+search={name}", *mine,
                        *runs])
    except MissingConfigException as e:
        what = f"search={search}" if search else f"learner={learner}"
        raise UserError(f"tune: no search space for {what} ({str(e).splitlines()[0]}); "
                        f"declare one in conf/search/{name}.yaml") from None
    except HydraException as e:
        raise UserError(f"tune: {str(e).strip().splitlines()[0]}") from None


def _check_counts(tune: dict[str, Any]) -> None:
    """``tune.trials``, ``tune.jobs`` and ``tune.workers``: whole numbers >= 1."""
    for k in ("trials", "jobs", "workers"):
        if not isinstance(tune[k], int) or tune[k] < 1:
            raise ConfigError(f"tune.{k}", f"must be a whole number >= 1; got {tune[k]!r}")


def _show(study_: Study, space: dict[str, Any]) -> None:
    """Print the study's trials as a Markdown table (``--show``)."""
    if not study_.path.is_file():
        raise UserError(f"tune: no study at {study_.path}; run it first")
    study = study_.load()
    print(trials_markdown(study, space, {t.number for t in study_.budget(study)},
                          study.user_attrs.get("validation", {})))


def _main(argv: list[str], show: bool = False, check: bool = False) -> int:
    study_, tune, space = _study(argv)
    if show:
        _show(study_, space)
        return 0
    study = study_.open()
    study_.open_mlflow(study)
    used = study_.budget_used(study)
    print(f"tune: {study_.name}: {used} of {tune['trials']} trials done; {len(study_.scenes)} "
          f"scenes x {len(study_.seeds)} seeds ({study_.seeds[0]}-{study_.seeds[-1]}) per "
          f"trial; journal {study_.path}", file=sys.stderr, flush=True)
    status = "FAILED"
    try:
        if tune["workers"] > 1 and used < tune["trials"]:
            launch_workers(study_, argv, tune["workers"])
        with ProcessPoolExecutor(tune["jobs"]) as pool:
            while study_.budget_used(study) < tune["trials"]:
                study_.run_trial(study, study.ask(), pool)
            if check:
                study_.validate(study, pool)
        status = "FINISHED"
    except KeyboardInterrupt:
        status = "KILLED"
        raise
    finally:
        study_.close_mlflow(study, status)
        _write_chosen(study_, study, tune, space)
    print(f"tune: {study_.name}: done; {study_.describe_best(study)}", file=sys.stderr)
    return 0



def _write_chosen(study_: Study, study: Any, tune: dict[str, Any], space: dict[str, Any]
                  ) -> None:
    """Write the best values so far where ``tune.write`` says and say where; a study that
    writes none and tunes more than the learner's keys prints the chosen trial."""
    path = study_.write_best(study) if tune.get("write") else None
    if path:
        print(f"tune: best values so far in {path}", file=sys.stderr)
    elif not learner_keys_only(space):
        print(study_.describe_chosen(study), file=sys.stderr)


if __name__ == "__main__":
    sys.exit(main())
