"""The SB3 learners through the app as a user runs them: a sweep beside the other
learners on the joblib launcher, every round in a real MLflow store, resume, a warm
start from a stored state; and the plugin's absence."""

from __future__ import annotations

import subprocess
import sys

import pytest

SHORT = ["env=static", "max_rounds=2", "eval_rounds=1", "sim.round_time_limit_s=30"]

pytestmark = pytest.mark.slow


def _app(tmp_path, *args, timeout=600):
    return subprocess.run([sys.executable, "-m", "hcnm_lab", *args], cwd=tmp_path,
                          capture_output=True, text=True, timeout=timeout)


def test_a_sweep_logs_sb3_learners_beside_hcnm_and_resumes(tmp_path, store_at):
    from mlflow import MlflowClient

    uri = store_at(tmp_path / "mlflow.db")
    args = ["-m", "hydra/launcher=joblib", "hydra.launcher.n_jobs=2",
            "learner=hcnm,dqn,ppo", *SHORT, f"tracking.uri={uri}"]
    p = _app(tmp_path, *args, "hydra.sweep.dir=sweep1")
    assert p.returncode == 0, p.stderr[-3000:]
    client = MlflowClient(uri)
    runs = [r for r in client.search_runs([e.experiment_id for e in
                                           client.search_experiments()])
            if r.data.tags.get("learner")]
    assert sorted(r.data.tags["learner"] for r in runs) == ["dqn", "hcnm", "ppo"]
    for r in runs:
        assert r.info.status == "FINISHED"
        for key in ("round/success", "round/spl", "round/collisions", "round/decisions"):
            steps = [m.step for m in client.get_metric_history(r.info.run_id, key)]
            assert steps == [1, 2], (r.data.tags["learner"], key, steps)
        assert "eval_mean/spl" in r.data.metrics
        assert r.data.params["learner.name"] == r.data.tags["learner"]
    dqn = next(r for r in runs if r.data.tags["learner"] == "dqn")
    from hcnm_lab.config.composition import compose

    configured = compose(["learner=dqn"]).learner.hyperparams.target_update_interval
    assert dqn.data.params["learner.hyperparams.target_update_interval"] == str(configured)
    assert "learner/epsilon" in dqn.data.metrics
    # resume=true: the same sweep again runs nothing
    p = _app(tmp_path, *args, "resume=true", "hydra.sweep.dir=sweep2")
    assert p.returncode == 0, p.stderr[-3000:]
    assert "all 3 jobs finished (3 skipped by resume)" in p.stderr
    # a warm start from the state DQN's run stored (learner.init_from=mlflow run)
    from hcnm_lab.tracking import store

    state = store.download(client, dqn.info.run_id, "learner_state.json", str(tmp_path))
    p = _app(tmp_path, "learner=dqn", *SHORT, f"learner.init_from={state}",
             "tracking=console", "seed=5")
    assert p.returncode == 0, p.stderr[-3000:]
    assert p.stdout.splitlines()[0].split()[:2] == ["round", "kind"]


def test_bad_sb3_keys_exit_2_with_one_line(tmp_path):
    p = _app(tmp_path, "learner=ppo", "+learner.hyperparams.n_step=3", "tracking=none")
    assert p.returncode == 2
    assert p.stderr.strip().startswith("error: learner.hyperparams.n_step: PPO takes no such "
                                       "argument (did you mean 'n_steps'?)")
    assert len(p.stderr.strip().splitlines()) == 1


def test_without_the_plugin_the_known_learners_are_listed(run_without_plugin):
    code = "import runpy\nrunpy.run_module('hcnm_lab', run_name='__main__')"
    proc = run_without_plugin(code, "learner=dqn", "tracking=none")
    assert proc.returncode == 2
    assert proc.stderr.strip().startswith("error: learner=dqn: unknown option 'dqn' of "
                                          "config group 'learner'; options: cnm, hcnm, hrlm")


def test_bench_learning_takes_sb3_learners_as_any_other(capsys):
    import json

    from hcnm_lab.bench import main

    main(["learning", "--json", "--seeds", "1", "--jobs", "1", "--scenes", "static",
          "--learners", "hcnm", "ppo", "max_rounds=2", "sim.round_time_limit_s=30"])
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [(r["scene"], r["learner"], r["runs"]) for r in rows] == [
        ("static", "hcnm", 1), ("static", "ppo", 1)]
    assert 0.0 <= rows[1]["converged_share"] <= 1.0 and "eval_spl" in rows[1]
