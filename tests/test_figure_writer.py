"""The figures as a companion writer (hcnm_lab.figures.writer): the rounds the MLflow
writer hands on become the run's two figures, the pixels RunFigures draws from the same
data; a figure that fails is a problem line, never an exception that would cost the run
its status; and ``drawing`` composes one only when the run's settings ask for figures."""

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

from hcnm_lab.config.assemble import assemble
from hcnm_lab.core.layout import run_layout
from hcnm_lab.figures.run import RunFigures
from hcnm_lab.figures.writer import FigureWriter
from hcnm_lab.tracking.mlflow_writer import drawing
from hcnm_lab.tracking.spec import RunSpec

STEPS = [(1, False), (2, False), (3, True)]


@pytest.fixture(scope="module")
def layout():
    return run_layout(assemble(["env=mixed"], path_ratio=False)[1])


def _rounds(layout):
    """Results as the runner hands them: a trajectory (time, x, y, heading, subtask,
    collision rows), a learning round's path probabilities and states."""
    rng = np.random.default_rng(1)
    out = []
    for step, ev in STEPS:
        n = 30
        traj = [tuple(r) for r in np.column_stack([
            np.arange(n), 1.5 + np.cumsum(rng.random(n)) * 0.2,
            1.5 + np.cumsum(rng.random(n)) * 0.2, np.zeros(n), np.zeros(n),
            rng.random(n) < 0.1])]
        probs = {} if ev else {sub: {p: float(rng.random()) for p in ps}
                               for sub, ps in layout.paths.items()}
        out.append((step, SimpleNamespace(trajectory=traj, evaluation=ev, path_probs=probs,
                                          states={} if ev else {"static": f"state {step}"})))
    return out


def _pixels(path) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(path).convert("RGBA"))


def test_the_writer_draws_what_run_figures_draws_from_the_same_rounds(tmp_path, layout):
    w = FigureWriter(STEPS, title="a run")
    w.describe(layout)
    plain = RunFigures(layout.scene, layout.paths, STEPS, title="a run")
    for step, result in _rounds(layout):
        w.log_round(step, {"collisions": 0.0}, result)
        plain.add(step, result.evaluation, np.asarray(result.trajectory, dtype=float),
                  result.path_probs, result.states)
    w.save(tmp_path / "w")
    files = plain.save(tmp_path / "plain")
    assert w.problems == []
    for f in files:
        assert np.array_equal(_pixels(tmp_path / "w" / f.name), _pixels(f)), f.name


def test_a_failing_figure_is_a_problem_line_and_later_rounds_are_skipped(tmp_path, layout):
    w = FigureWriter(STEPS, title="a run")
    w.describe(layout)
    rounds = _rounds(layout)
    bad = SimpleNamespace(**{**vars(rounds[0][1]), "trajectory": [(0.0, 1.0)]})  # 2 columns
    w.log_round(1, {}, bad)
    w.log_round(2, {}, rounds[1][1])  # not drawn: the figures were dropped
    w.save(tmp_path / "out")
    assert len(w.problems) == 1 and w.problems[0].startswith("figures: IndexError"), w.problems
    assert not (tmp_path / "out").exists()

    broken = FigureWriter(STEPS)
    broken.describe(SimpleNamespace(scene=None, paths={}))  # no scene to draw on
    broken.log_round(1, {}, rounds[0][1])
    broken.save(tmp_path / "none")
    assert len(broken.problems) == 1 and broken.problems[0].startswith("figures: ")


def test_a_run_draws_only_when_its_settings_ask_for_figures():
    spec = RunSpec(uri="sqlite:///x.db", experiment="e", experiment_id=None, run_name="r",
                   tags={}, config={}, dt=0.1, output_dir=None, artifacts=True,
                   figures=True, steps=STEPS)
    assert [type(c) for c in drawing(spec)] == [FigureWriter]
    assert drawing(spec)[0].steps == STEPS and drawing(spec)[0].title == "r"
    assert drawing(dataclasses.replace(spec, figures=False)) == []
    assert drawing(dataclasses.replace(spec, artifacts=False)) == []
