"""What the MLflow UI opens on: experiment tags that make it show training runs and the
comparison of learners first.

MLflow 3's UI opens an experiment in its GenAI view ("Send your first trace") unless told
otherwise. Two experiment tags, set when this package creates an experiment
(the MLflow writer and the sweep callback pass them to
:func:`hcnm_lab.tracking.store.open_experiment`), tell it:

- ``mlflow.experimentKind = custom_model_development``: the experiment holds training
  runs (read by the MLflow 3 UIs that pick the view per experiment; the 3.18 UI this was
  checked with follows its own GenAI / Model training switch instead, which
  ``workflowType=machine_learning`` in the address sets and the browser remembers).
- ``mlflow.sharedViewState.hcnm``: a saved view of the runs page (MLflow's "shared
  view", opened with ``viewStateShareKey=hcnm`` in the address): runs grouped by
  learner, the summary columns in the table (:data:`TABLE_COLUMNS`), sorted by success,
  and as the first charts the success and collisions of every round
  (:data:`CHART_METRICS`), one line per learner.

:func:`runs_url` is the address that opens all of that. ``docs/tracking.md`` says how to
use it; ``tests/test_ui.py`` checks it in headless Chromium when one is installed.
"""

from __future__ import annotations

import json
from typing import Any

from hcnm_lab import metrics
from hcnm_lab.errors import UserError, one_line_errors
from hcnm_lab.tracking import store

KIND_TAG = "mlflow.experimentKind"
#: MLflow's name for an experiment of training runs.
KIND = "custom_model_development"
#: The key of the saved view; the tag is ``mlflow.sharedViewState.<key>``.
VIEW_KEY = "hcnm"
VIEW_TAG_PREFIX = "mlflow.sharedViewState."
#: Tags shown as columns: what tells runs apart.
TAG_COLUMNS = ("learner", "scene", "seed", "phase")
#: Summary metrics shown as columns, as stored (``eval/success`` is stored as
#: ``eval_mean/success``).
TABLE_COLUMNS = tuple(metrics.stored_key(metrics.REPORT_COLUMNS[c]) for c in (
    "success", "converged_round", "convergence_time_s", "eval_success", "eval_collisions",
    "eval_path_ratio"))
#: Per-round metrics charted first, one line per learner (averaged over its runs).
CHART_METRICS = ("round/success", "round/collisions")
SECTION = "hcnm-comparison"


def _column(kind: str, key: str) -> str:
    """A column of the runs table as the UI names it: ``metrics.`run/success```."""
    return f"{kind}.`{key}`"


def _line_chart(key: str) -> dict[str, Any]:
    return {"type": "LINE", "uuid": f"hcnm-{key.replace('/', '-')}", "metricKey": key,
            "selectedMetricKeys": [key], "xAxisKey": "step", "scaleType": "linear",
            "xAxisScaleType": "linear", "lineSmoothness": 0, "range": {}, "deleted": False,
            "isGenerated": False, "metricSectionId": SECTION, "useGlobalXaxisKey": False,
            "useGlobalLineSmoothing": False}


def view_state() -> dict[str, Any]:
    """The saved view of the runs page (the shape MLflow's UI stores its own in)."""
    return {
        "selectedColumns": [_column("tags", t) for t in TAG_COLUMNS]
        + [_column("metrics", m) for m in TABLE_COLUMNS],
        "orderByKey": _column("metrics", TABLE_COLUMNS[0]),
        "orderByAsc": False,
        "groupBy": {"groupByKeys": [{"mode": "tag", "groupByData": "learner"}],
                    "aggregateFunction": "average"},
        "compareRunSections": [{"uuid": SECTION, "name": "Learners compared: success and "
                                "collisions per round", "display": True,
                                "isReordered": True, "deleted": False,
                                "isGenerated": False}],
        "compareRunCharts": [_line_chart(m) for m in CHART_METRICS],
        "isAccordionReordered": True,
    }


def experiment_tags() -> dict[str, str]:
    """The tags a new experiment gets."""
    return {KIND_TAG: KIND, VIEW_TAG_PREFIX + VIEW_KEY: json.dumps(view_state())}


def runs_url(server: str, experiment_id: str, charts: bool = False) -> str:
    """The address of an experiment's runs page in the saved view: the table, or with
    ``charts`` the charts (``server`` as ``mlflow ui`` prints it)."""
    mode = "CHART" if charts else "TABLE"
    return (f"{server.rstrip('/')}/#/experiments/{experiment_id}/runs?viewStateShareKey="
            f"{VIEW_KEY}&compareRunsMode={mode}&workflowType=machine_learning")


def tag_experiment(uri: str, name: str) -> str:
    """Give an existing experiment (made before these tags, or by other code) the tags
    :func:`experiment_tags` gives a new one; returns its id.

    Raises:
        UserError: No such experiment (one line naming the ones there are).
    """
    c = store.open_store(uri)
    exp = c.get_experiment_by_name(name)
    if exp is None:
        known = ", ".join(sorted(e.name for e in c.search_experiments())) or "none"
        raise UserError(f"no experiment {name!r} at {uri}; experiments there: {known}")
    for k, v in experiment_tags().items():
        c.set_experiment_tag(exp.experiment_id, k, v)
    return exp.experiment_id


@one_line_errors
def main(argv: list[str] | None = None) -> int:
    """``python -m hcnm_lab.tracking.ui --experiment <name> [--tracking-uri <uri>]
    [--server http://127.0.0.1:5000]``: tag the experiment and print the two addresses
    (table, charts) that open it in ``mlflow ui``."""
    import argparse

    p = argparse.ArgumentParser(prog="python -m hcnm_lab.tracking.ui", description=main.__doc__)
    p.add_argument("--experiment", required=True)
    p.add_argument("--tracking-uri", help="default: sqlite:///<cwd>/mlflow.db")
    p.add_argument("--server", default="http://127.0.0.1:5000",
                   help="where mlflow ui serves (default %(default)s)")
    a = p.parse_args(argv)
    eid = tag_experiment(store.resolve_uri(a.tracking_uri), a.experiment)
    print(f"runs table: {runs_url(a.server, eid)}\ncharts:     {runs_url(a.server, eid, True)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
