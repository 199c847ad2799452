"""Resuming (``resume=true``): what the store already holds of a run, asked of the store,
never of a writer (a writer writes and closes).

:func:`finished_run` is what the app asks before it builds a writer: a FINISHED run
with this exact config (the ``config_hash`` tag) in the run's experiment, and, for a
phase whose learner the next phase starts from, that run's learner state copied where
the next phase reads it. By default the question goes to this process's tracking helper
(:func:`hcnm_lab.tracking.background.ask`), which has MLflow loaded already, so a
skipped sweep job never imports MLflow itself; with ``tracking.background=false`` it is
answered here. Either way the answer comes from :func:`answer`.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path
from typing import Any

from hcnm_lab.core import metrics
from hcnm_lab.core.errors import StoreError
from hcnm_lab.tracking import store
from hcnm_lab.tracking.spec import RunSpec, run_spec


def finished_run(settings: Any, cfg: Any = None, job: dict | None = None,
                 state_to: str | None = None) -> dict[str, Any] | None:
    """The summary of a FINISHED run with this config, under a fresh run's keys
    (:func:`hcnm_lab.core.metrics.summary_from_stored`), and ``resumed_from`` (its id); None
    if there is none, or if ``state_to`` is given and the run stored no learner state
    (the next phase needs it: the phase is played again).

    Args:
        settings: The run's settings (its tracking block routes the question).
        cfg: The resolved config (its digest finds the run).
        job: The sweep job's tags and routing, if any.
        state_to: Copy the found run's ``learner_state.json`` to this path.

    Raises:
        UserError: The store is unreachable, or cannot be searched (one line).
    """
    spec = run_spec(settings, cfg, job)
    if not spec.tags.get("config_hash"):
        return None
    store.check_reachable(spec.uri)
    if settings.tracking.background:
        from hcnm_lab.tracking.background import ask

        return ask(spec.uri, "finished_run", spec, _absolute(state_to))
    return answer("finished_run", spec, _absolute(state_to))


def _absolute(path: str | None) -> str | None:
    """``path`` from here, for a helper working in another folder."""
    return None if path is None else str(Path(path).resolve())


def answer(op: str, *args: Any) -> Any:
    """Answer one question for the store where MLflow is loaded (the helper, or this
    process): ``finished_run`` (``spec``, ``state_to``)."""
    if op != "finished_run":
        raise ValueError(f"no such question for the store: {op!r}")
    return _finished(*args)


def _finished(spec: RunSpec, state_to: str | None) -> dict[str, Any] | None:
    from hcnm_lab.core.startup import loading
    from hcnm_lab.tracking.ui import experiment_tags

    with loading():  # MLflow's modules, the first time in this process
        if spec.experiment_id:  # a sweep job: the parent made the experiment
            c, experiment = store.open_store(spec.uri), spec.experiment_id
        else:
            c, experiment = store.open_experiment(spec.uri, str(spec.experiment),
                                                  probe=False, tags=experiment_tags())
    try:
        runs = c.search_runs(
            [experiment],
            filter_string=f"tags.config_hash = '{spec.tags['config_hash']}' "
                          "and attributes.status = 'FINISHED'",
            max_results=1, order_by=["attributes.start_time DESC"])
    except Exception as e:
        raise StoreError(spec.uri, "the search for a finished run failed "
                         f"({store.first_line(e)})") from None
    if not runs:
        return None
    r = runs[0]
    if state_to is not None:
        try:
            with tempfile.TemporaryDirectory() as tmp:
                shutil.copyfile(store.download(c, r.info.run_id, "learner_state.json", tmp),
                                state_to)
        except Exception:  # noqa: BLE001 (no such artifact, any store error: play the phase)
            return None
    out: dict[str, Any] = metrics.summary_from_stored(r.data.metrics)
    out["resumed_from"] = r.info.run_id
    return out
