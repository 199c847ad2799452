"""Draw the figures of stored runs: ``python -m hcnm_lab.draw --experiment paper``.

A sweep's jobs draw no figures by default (``tracking.figures: null``: drawn for single
runs only), since drawing them took a fifth of the paper sweep's CPU (docs/speed.md).
This command draws them afterwards, for the runs you want, from what each run stored;
nothing is simulated again:

- the scene and the learner's behaviour paths, from the run's resolved config
  (``config.yaml``), built as the run built them;
- each round's path and collisions, from its trajectory (``trajectories/*.parquet``);
- the behaviour-path probabilities, from ``path_probabilities.parquet`` (or, for a run
  stored before it, the ``paths/*`` metrics);
- the states under the probability panels' titles, from ``round_states.json``.

It draws them with :class:`hcnm_lab.figures.run.RunFigures`, as a live run does, and logs
them to the run as ``figures/paths.png`` and ``figures/path_probabilities.png``: the
same pixels the run would have stored with ``tracking.figures=true``
(``tests/test_draw.py``). Runs that already have figures are left alone unless
``--force``; runs without trajectories (``tracking.artifacts=false``, a sweep's parent
run) are counted and skipped.

    python -m hcnm_lab.draw --experiment paper [--experiment transfer] [--sweep ID]
    python -m hcnm_lab.draw --run <run id> [--run <run id> ...] [--force]
"""

from __future__ import annotations

import argparse
import re
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from hcnm_lab.core.errors import one_line_errors
from hcnm_lab.core.files import FileRefused, load_json


def draw_run(client: Any, run: Any, out: Path, uri: str | None = None) -> list[Path]:
    """Draw a stored run's (an MLflow ``Run``'s) two figures into folder ``out``.

    Returns:
        The files written (``paths.png``, and ``path_probabilities.png`` when the run
        logged path probabilities).

    Raises:
        ReportError: The run stored no trajectory.
    """
    from hcnm_lab.config.assemble import assemble
    from hcnm_lab.config.plugins import load_plugins
    from hcnm_lab.core.layout import run_layout
    from hcnm_lab.figures.run import RunFigures
    from hcnm_lab.report.runs import path_history, run_config, trajectories

    run_id = run.info.run_id
    rounds = trajectories(run_id, uri)  # first: a run without them is skipped cheaply
    load_plugins()
    cfg = run_config(run_id, uri)
    if isinstance(cfg.get("learner"), dict):
        # the figures need the learner's behaviour paths, not what it had learned: a
        # warm-started phase's state file may be long gone (a sweep's are temporary)
        cfg["learner"]["init_from"] = None
    _, world = assemble(cfg=cfg, record=False, path_ratio=False)
    layout = run_layout(world)
    probs = dict(zip(*path_history(run_id, uri, layout.paths), strict=True))
    states = _round_states(client, run_id)
    figs = RunFigures(layout.scene, layout.paths, [(r.step, r.evaluation) for r in rounds],
                      title=run.info.run_name)
    for r in rounds:
        learned = None if r.evaluation else probs.get(r.step)
        figs.add(r.step, r.evaluation, r.table, learned,
                 None if learned is None else states.get(r.step, {}))
    return figs.save(out)


def _round_states(client: Any, run_id: str) -> dict[int, dict[str, str]]:
    """``round_states.json`` by step (empty if the run did not store it)."""
    from hcnm_lab.tracking.store import download

    with tempfile.TemporaryDirectory() as tmp:
        try:
            path = download(client, run_id, "round_states.json", tmp)
        except Exception:  # stored before round_states.json existed: titles without states
            return {}
        data = load_json(path, f"run {run_id}", "round states", name="round_states.json")
        try:
            return {int(k): dict(v) for k, v in data.items()}
        except (AttributeError, TypeError, ValueError):
            raise FileRefused(f"run {run_id}", "round_states.json", "must map each round "
                              "number to that round's states") from None


def runs_to_draw(client: Any, experiments: list[str], sweep: str | None,
                 run_ids: list[str]) -> list[Any]:
    """The named runs, then every run of the named experiments (one sweep's if given),
    oldest first, without the sweeps' parent runs.

    Raises:
        UserError: An experiment or a run that the store does not hold.
    """
    return _named_runs(client, run_ids) + _runs_of(
        client, _experiment_ids(client, experiments), sweep)


def _named_runs(client: Any, run_ids: list[str]) -> list[Any]:
    """The runs ``run_ids``, in order.

    Raises:
        ReportError: A run that the store does not hold.
    """
    from hcnm_lab.report.runs import ReportError

    found = []
    for rid in run_ids:
        try:
            found.append(client.get_run(rid))
        except Exception as e:
            raise ReportError(f"no run {rid!r} in the store ({type(e).__name__})") from e
    return found


def _experiment_ids(client: Any, experiments: list[str]) -> list[str]:
    """The ids of the named experiments, in order.

    Raises:
        ReportError: An experiment that the store does not hold (the message names
            those there).
    """
    from hcnm_lab.report.runs import ReportError

    ids = []
    for name in experiments:
        exp = client.get_experiment_by_name(name)
        if exp is None:
            known = ", ".join(sorted(e.name for e in client.search_experiments())) or "none"
            raise ReportError(f"no experiment {name!r} in the store; experiments there: {known}")
        ids.append(exp.experiment_id)
    return ids


def _runs_of(client: Any, ids: list[str], sweep: str | None) -> list[Any]:
    """Every run of the experiments ``ids`` (of ``sweep`` if given), page by page, oldest
    first, without the sweeps' parent runs."""
    found = []
    token = None
    while ids:
        page = client.search_runs(ids, filter_string=f"tags.sweep_id = '{sweep}'" if sweep
                                  else "", max_results=1000,
                                  order_by=["attributes.start_time ASC"], page_token=token)
        found += [r for r in page if r.data.tags.get("sweep_parent") != "true"]
        token = page.token
        if not token:
            break
    return found


def _draw_and_log(client: Any, run: Any, force: bool, uri: str | None) -> str:
    """Draw one run's figures and log them to it, unless it has some (and not
    ``force``); what became of it: ``drawn``, ``had figures``, ``no trajectory`` or
    ``failed`` (a warning line says why)."""
    from hcnm_lab.report.runs import ReportError
    from hcnm_lab.tracking.store import first_line

    rid = run.info.run_id
    try:
        if not force and client.list_artifacts(rid, "figures"):
            return "had figures"
        with tempfile.TemporaryDirectory() as tmp:
            draw_run(client, run, Path(tmp), uri)
            client.log_artifacts(rid, tmp, "figures")
        return "drawn"
    except ReportError:  # no trajectory: nothing to draw
        return "no trajectory"
    except Exception as e:  # one run's problem is its own: the others are drawn
        print(f"warning: run {rid} ({run.info.run_name}): figures not stored: "
              f"{first_line(e)}", file=sys.stderr)
        return "failed"


@one_line_errors
def main(argv: list[str] | None = None) -> int:
    """Command line: see the module docstring."""
    p = _parser()
    a = p.parse_args(argv)
    _check_arguments(p, a)

    from hcnm_lab.report.runs import store_client

    client = store_client(a.tracking_uri)
    runs = runs_to_draw(client, a.experiment, a.sweep, a.run)
    t0 = time.perf_counter()
    count = {"drawn": 0, "had figures": 0, "no trajectory": 0, "failed": 0}
    for i, run in enumerate(runs, 1):
        count[_draw_and_log(client, run, a.force, a.tracking_uri)] += 1
        if i % 20 == 0 or i == len(runs):
            print(f"draw: {i} of {len(runs)} runs looked at, {count['drawn']} drawn "
                  f"({time.perf_counter() - t0:.0f} s)", file=sys.stderr)
    print(_summary(count, t0))
    return 1 if count["failed"] else 0


def _parser() -> argparse.ArgumentParser:
    """The command line's arguments."""
    p = argparse.ArgumentParser(
        prog="python -m hcnm_lab.draw",
        description="Draw the figures of stored runs (a sweep's runs store none by "
                    "default) and log them to each run.")
    p.add_argument("--experiment", action="append", default=[],
                   help="MLflow experiment name (repeat for several)")
    p.add_argument("--sweep", help="with --experiment: only the runs of this sweep id")
    p.add_argument("--run", action="append", default=[], help="MLflow run id (repeat)")
    p.add_argument("--tracking-uri", help="MLflow store; default $MLFLOW_TRACKING_URI, "
                   "else sqlite:///<cwd>/mlflow.db")
    p.add_argument("--force", action="store_true",
                   help="draw runs that have figures again")
    return p


def _check_arguments(p: argparse.ArgumentParser, a: argparse.Namespace) -> None:
    """Refuse (``p.error``) a command line that names no runs, or a sweep without an
    experiment or that is no sweep id."""
    if not a.experiment and not a.run:
        p.error("name the runs: --experiment NAME and/or --run RUN_ID")
    if a.sweep and not a.experiment:
        p.error("--sweep needs --experiment")
    if a.sweep and not re.fullmatch(r"[\w.-]+", a.sweep):
        p.error(f"--sweep: not a sweep id: {a.sweep!r} (e.g. 20261217-120045-875014)")


def _summary(count: dict[str, int], t0: float) -> str:
    """The closing line: how many runs were drawn, had figures, stored no trajectory or
    failed, and the time since ``t0``."""
    drawn, had, failed = count["drawn"], count["had figures"], count["failed"]
    return (f"drew the figures of {drawn} run{'s' * (drawn != 1)}; {had} had figures"
            f"{' (--force draws them again)' if had else ''}, {count['no trajectory']} "
            "stored no trajectory" + (f", {failed} failed (warnings above)" if failed else "")
            + f" ({time.perf_counter() - t0:.1f} s)")


if __name__ == "__main__":
    sys.exit(main())
