"""Multirun sweeps through real Hydra launchers into a fresh SQLite store: the parent run
and its nested children, every round of every job, failing jobs, resume, and worker
reuse without leaked state. Each sweep is a subprocess, as a user would type it."""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from mlflow.tracking import MlflowClient

from hcnm_lab.testing import processes

#: Every test here starts processes (runs, sweeps, servers, a browser) or reads many
#: runs back: the full suite only, not the fast tier (-m "not slow").
pytestmark = pytest.mark.slow

SHORT = ["max_rounds=2", "sim.round_time_limit_s=60"]
ROUNDS = 2 + 1  # learning rounds + the evaluation round


def sweep(tmp_path: Path, *args: str, sweep_dir: str = "sweep",
          timeout: float = 300) -> subprocess.CompletedProcess:
    """``python -m hcnm_lab -m <args>`` in ``tmp_path``."""
    return subprocess.run([sys.executable, "-m", "hcnm_lab", "-m", *args,
                           f"hydra.sweep.dir={sweep_dir}"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=timeout)


def runs_of(uri: str, experiment: str):
    """(client, parent run, children by job number) of the one sweep in ``experiment``."""
    c = MlflowClient(uri)
    exp = c.get_experiment_by_name(experiment)
    assert exp is not None
    runs = c.search_runs([exp.experiment_id], max_results=1000)
    parents = [r for r in runs if r.data.tags.get("sweep_parent") == "true"]
    assert len(parents) == 1
    parent = parents[0]
    children = {r.data.tags["job_num"]: r for r in runs if r is not parent}
    return c, parent, children


def history(c: MlflowClient, run_id: str, key: str) -> list[tuple[int, float | str]]:
    """(step, value) of a metric; NaN as ``"nan"`` so that equal histories compare equal."""
    return [(m.step, "nan" if math.isnan(m.value) else m.value)
            for m in c.get_metric_history(run_id, key)]


def progress_lines(stderr: str) -> list[tuple[int, int, int]]:
    """(done, total, failed) of each progress line a sweep printed."""
    out = []
    for line in stderr.splitlines():
        m = re.match(r"sweep \S+: (\d+) of (\d+) jobs done, (\d+) failed \(\d+ s\)$", line)
        if m:
            out.append(tuple(int(g) for g in m.groups()))
    return out


def test_progress_counts_the_jobs_of_its_sweep_as_they_end(tmp_path):
    """Each look reads the status files not read yet and prints a line only when more
    jobs are done; another sweep's files in the same folder are not counted."""
    import io

    from hcnm_lab.tracking.sweep import STATUS_FILE, Progress

    out = io.StringIO()
    prog = Progress(tmp_path, "s1", 3, stream=out)

    def job(num: int, status: str, sweep_id: str = "s1") -> None:
        (tmp_path / str(num)).mkdir(exist_ok=True)
        (tmp_path / str(num) / STATUS_FILE).write_text(
            json.dumps({"sweep_id": sweep_id, "job_num": num, "status": status}))

    prog.check()
    job(0, "FINISHED")
    prog.check()
    prog.check()  # nothing new: no line
    job(1, "FAILED")
    job(9, "FAILED", sweep_id="another")
    prog.check()
    job(2, "SKIPPED")
    prog.start()
    prog.stop()  # a last look, whatever the thread saw
    assert progress_lines(out.getvalue()) == [(1, 3, 0), (2, 3, 1), (3, 3, 1)]
    # an interrupted sweep counts its finished jobs by these files, without a line: a job
    # of two phases (two FINISHED runs in the store) is one job
    job(3, "KILLED")
    shown = out.getvalue()
    assert prog.finished() == 2 and out.getvalue() == shown  # FINISHED and SKIPPED


def test_the_sweeps_end_reads_a_job_without_its_status_file_from_mlflow(tmp_path):
    """A job whose status file is not in the sweep folder (a cluster node without the
    shared folder) is counted from its MLflow run (status, run id, overrides), which the
    parent run's helper finds; the other jobs from their files."""
    from hcnm_lab.tracking.parent_run import ParentRun
    from hcnm_lab.tracking.sweep import STATUS_FILE, SweepCallback

    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    cb = SweepCallback()  # as its on_multirun_start leaves it
    cb.sweep_id = "s1"
    cb._parent = ParentRun(uri, "x", {"sweep_id": "s1"}, "sweep-s1")
    cb._parent.ready()
    cb.parent_run_id = cb._parent.run_id
    c = MlflowClient(uri)
    runs = {}
    for num, status in ((0, "FINISHED"), (1, "RUNNING"), (2, "FINISHED")):
        run = c.create_run(cb._parent.experiment_id,
                           tags={"mlflow.parentRunId": cb.parent_run_id, "job_num": str(num),
                                 "overrides": f"seed={num}"})
        if status != "RUNNING":
            c.set_terminated(run.info.run_id, status)
        runs[num] = run.info.run_id
    for num in (0, 2):  # job 1's node never wrote its file
        (tmp_path / str(num)).mkdir()
        (tmp_path / str(num) / STATUS_FILE).write_text(json.dumps(
            {"sweep_id": "s1", "job_num": str(num), "status": "FINISHED",
             "run_id": runs[num], "overrides": f"seed={num}"}))
    try:
        jobs = cb._collect(tmp_path, 3)
    finally:
        cb._parent.close()
    assert sorted(jobs) == ["0", "1", "2"]
    assert jobs["1"]["status"] == "FAILED" and jobs["1"]["run_id"] == runs[1]  # left RUNNING
    assert jobs["1"]["overrides"] == "seed=1"
    assert {jobs[n]["run_id"] for n in ("0", "2")} == {runs[0], runs[2]}
    assert jobs["0"]["status"] == jobs["2"]["status"] == "FINISHED"


def test_the_parent_run_is_made_by_a_helper_and_the_callback_ships_without_it(tmp_path):
    """The sweep's parent run is created by a helper process (the launching process does
    not import MLflow for it); the copy of the callback a launcher worker unpickles has no
    helper, and unpickling it imports no MLflow. A store that refuses the run says so in
    one line."""
    import pickle

    from hcnm_lab.core.errors import StoreError
    from hcnm_lab.tracking.parent_run import ParentRun
    from hcnm_lab.tracking.sweep import SweepCallback

    uri = f"sqlite:///{tmp_path / 'mlflow.db'}"
    cb = SweepCallback()
    cb._parent = ParentRun(uri, "x", {"sweep_id": "s1"}, "sweep-s1")
    cb._parent.ready()
    cb.parent_run_id = cb._parent.run_id
    blob = tmp_path / "callback.pkl"
    blob.write_bytes(pickle.dumps(cb))
    code = ("import pickle, sys; cb = pickle.loads(open(sys.argv[1], 'rb').read()); "
            "print(cb.parent_run_id, cb._parent, 'mlflow' in sys.modules)")
    p = subprocess.run([sys.executable, "-c", code, str(blob)], capture_output=True,
                       text=True, check=True)
    assert p.stdout.split() == [cb.parent_run_id, "None", "False"]
    cb._parent.end({"sweep/jobs": 3.0}, "FINISHED")
    r = MlflowClient(uri).get_run(cb.parent_run_id)
    assert r.info.status == "FINISHED" and r.data.metrics == {"sweep/jobs": 3.0}
    assert r.info.run_name == "sweep-s1" and r.data.tags["sweep_id"] == "s1"
    assert cb._parent.proc.poll() == 0  # the helper is gone
    (tmp_path / "adir.db").mkdir()
    refused = ParentRun(f"sqlite:///{tmp_path / 'adir.db'}", "x", {}, "sweep-s2")
    with pytest.raises(StoreError) as e:
        refused.ready()
    refused.close()
    assert "\n" not in str(e.value) and "adir.db" in str(e.value)


def test_jobs_run_here_share_their_helper_with_the_parent_run(tmp_path, store_at):
    """When a sweep's jobs run in the launching process, the parent run is served by the
    run helper those jobs use, between them: one MLflow import, not two (no parent-run
    process); a helper that is gone is replaced for the next request."""
    from hcnm_lab.app import run
    from hcnm_lab.config.composition import compose
    from hcnm_lab.tracking import background
    from hcnm_lab.tracking.parent_run import ParentRun

    uri = store_at(tmp_path / "mlflow.db")
    parent = ParentRun(uri, "here", {"sweep_id": "s3"}, "sweep-s3", jobs_here=True)
    parent.ready()
    assert parent.proc is None  # no process of its own
    lent = background._Helper._idle[-1]  # the run helper it borrowed, given back
    assert lent.proc.poll() is None
    made = len(background._Helper._all)
    run(compose(["max_rounds=1", "eval_rounds=0", "sim.round_time_limit_s=20",
                 f"tracking.uri={uri}", "tracking.experiment=here",
                 "tracking.progress=false", "tracking.figures=false"]))
    # the run took that same helper and gave it back: no helper more
    assert background._Helper._idle[-1] is lent and len(background._Helper._all) == made
    helpers = [lent]
    helpers[0].proc.kill()
    helpers[0].proc.wait()
    assert parent.children() == []  # a new helper answers (the run above has no parent)
    parent.end({"sweep/jobs": 1.0}, "FINISHED")
    c = MlflowClient(uri)
    r = c.get_run(parent.run_id)
    assert r.info.status == "FINISHED" and r.data.metrics == {"sweep/jobs": 1.0}
    exp = c.get_experiment_by_name("here")
    assert len(c.search_runs([exp.experiment_id])) == 2  # the parent and the run


def test_joblib_sweep_two_workers_nests_every_run_and_round(tmp_path, store_at):
    db = tmp_path / "store" / "mlflow.db"
    db.parent.mkdir()
    uri = f"sqlite:///{db}"
    p = sweep(tmp_path, "hydra/launcher=joblib", "hydra.launcher.n_jobs=2",
              "learner=hcnm,hrlm", "seed=0,0", *SHORT, f"tracking.uri={uri}")
    assert p.returncode == 0, p.stderr
    assert p.stderr.strip().splitlines()[-1].endswith("all 4 jobs finished"), p.stderr
    shown = progress_lines(p.stderr)  # while the jobs ran: one line per job that ended
    assert shown and shown == sorted(shown) and shown[-1] == (4, 4, 0), p.stderr
    c, parent, children = runs_of(uri, "hcnm-mixed")
    assert "mlflow.sharedViewState.hcnm" in c.get_experiment_by_name("hcnm-mixed").tags
    sweep_id = parent.data.tags["sweep_id"]
    assert parent.info.status == "FINISHED"
    assert parent.data.metrics["sweep/jobs"] == 4 and parent.data.metrics["sweep/failed"] == 0
    assert sorted(children) == ["0", "1", "2", "3"]
    for num, r in children.items():
        assert r.info.status == "FINISHED", num
        assert r.data.tags["mlflow.parentRunId"] == parent.info.run_id
        assert r.data.tags["sweep_id"] == sweep_id
        assert r.info.start_time >= parent.info.start_time  # parent (and store) first
        assert [s for s, _ in history(c, r.info.run_id, "round/success")] == [1, 2]
        assert [s for s, _ in history(c, r.info.run_id, "eval/success")] == [ROUNDS]
        assert "run/converged_round" in r.data.metrics
        assert r.data.tags["overrides"].startswith(f"learner={r.data.tags['learner']} seed=0")
    # two workers ran four jobs: some worker was reused ...
    pids = [r.data.tags["worker_pid"] for r in children.values()]
    assert len(set(pids)) <= 2 < len(pids)
    # ... and identical configs gave identical rounds, whichever worker ran them second
    for a, b in (("0", "1"), ("2", "3")):
        ra, rb = children[a], children[b]
        assert ra.data.tags["config_hash"] == rb.data.tags["config_hash"]
        for key in ra.data.metrics:
            if "wall_time" not in key:
                assert history(c, ra.info.run_id, key) == history(c, rb.info.run_id, key), key
    # the job folders keep nothing twice: artifacts went to the store
    assert not list((tmp_path / "sweep").glob("*/mlflow_artifacts"))

    # a job of the sweep is the run alone, bit for bit (its config composed once per
    # group choice in the worker, hcnm_lab/config/compose_cache.py; alone, by Hydra)
    alone = store_at(tmp_path / "alone.db")
    p = subprocess.run([sys.executable, "-m", "hcnm_lab", "learner=hcnm", "seed=0", *SHORT,
                        f"tracking.uri={alone}", "hydra.run.dir=alone"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    c1 = MlflowClient(alone)
    [lone] = c1.search_runs([c1.get_experiment_by_name("hcnm-mixed").experiment_id])
    job = next(r for r in children.values() if r.data.tags["learner"] == "hcnm")
    assert lone.data.tags["config_hash"] == job.data.tags["config_hash"]
    for key in job.data.metrics:
        if "wall_time" not in key:
            assert history(c1, lone.info.run_id, key) == history(c, job.info.run_id, key), key
    paths = [f.path for f in c1.list_artifacts(lone.info.run_id, "trajectories")]
    assert paths == [f.path for f in c.list_artifacts(job.info.run_id, "trajectories")]
    assert len(paths) >= 2
    for path in paths:
        a = pd.read_parquet(c1.download_artifacts(lone.info.run_id, path, str(tmp_path)))
        b = pd.read_parquet(c.download_artifacts(job.info.run_id, path, str(tmp_path)))
        pd.testing.assert_frame_equal(a, b, check_exact=True)

    # resume=true: the same sweep again (basic launcher, in one process) skips every job
    p = sweep(tmp_path, "learner=hcnm,hrlm", "seed=0,0", *SHORT, f"tracking.uri={uri}",
              "resume=true", sweep_dir="sweep2")
    assert p.returncode == 0, p.stderr
    assert "all 4 jobs finished (4 skipped by resume)" in p.stderr
    exp = c.get_experiment_by_name("hcnm-mixed")
    assert len(c.search_runs([exp.experiment_id])) == 4 + 2  # two parents, no new child


def test_a_jobs_result_goes_back_in_one_pipe_write(cfg_for):
    """What a job hands back to the launching process pickles into fewer than PIPE_BUF
    (4096) bytes once the sweep callback has seen it, so a worker killed while sending it
    cannot leave half a message for joblib's reader to wait on; with its configs, as Hydra
    makes it, it is several times that."""
    import copy
    import pickle

    from hydra.core.utils import JobReturn, JobStatus

    from hcnm_lab.tracking.sweep import SweepCallback

    cfg = cfg_for("env=mixed", "learner=hcnm")
    ret = JobReturn(overrides=["learner=hcnm", "env=mixed", "seed=7"], cfg=cfg,
                    hydra_cfg=copy.deepcopy(cfg), working_dir="/tmp/multirun/7",
                    task_name="__main__", status=JobStatus.COMPLETED, _return_value=1.0)
    assert len(pickle.dumps([ret])) > 8 * 4096
    SweepCallback().on_job_end(cfg, ret)
    assert len(pickle.dumps([ret])) < 4096
    assert ret.return_value == 1.0 and ret.overrides[-1] == "seed=7"


def _children(pid: int, marker: str) -> list[int]:
    """Live child processes of ``pid`` whose command line holds ``marker`` (from /proc)."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            ppid = int(stat.read_text().rsplit(")", 1)[1].split()[1])
            cmd = (stat.parent / "cmdline").read_bytes()
        except (OSError, IndexError, ValueError):
            continue
        if ppid == pid and marker.encode() in cmd:
            out.append(int(stat.parent.name))
    return out


def _helpers_under(folder: Path) -> list[int]:
    """Tracking helpers still running in a folder under ``folder`` (a run's cwd)."""
    return processes("hcnm_lab.tracking.helper", cwd_under=folder)


def test_a_sweep_whose_worker_is_killed_says_so_keeps_its_jobs_and_resumes(tmp_path,
                                                                         store_at):
    """SIGKILL to a joblib worker once jobs have finished (as the kernel's OOM killer
    would): the sweep exits 1 with one error line and a last line saying how many jobs
    finished and how to go on, no traceback; every job that finished is FINISHED with all
    its rounds, no run is left RUNNING; ``resume=true`` then runs every other job, once."""
    import signal
    import time

    uri = store_at(tmp_path / "mlflow.db")
    args = [sys.executable, "-m", "hcnm_lab", "-m", "hydra/launcher=joblib",
            "hydra.launcher.n_jobs=2", "seed=range(10)", *SHORT, f"tracking.uri={uri}"]
    proc = subprocess.Popen([*args, "hydra.sweep.dir=sweep"], cwd=tmp_path, text=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)  # its workers go with it below
    try:
        deadline = time.monotonic() + 240
        while len(list((tmp_path / "sweep").glob("*/hcnm_status.json"))) < 3:
            assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read()
            time.sleep(0.05)
        workers = _children(proc.pid, "LokyProcess")
        assert workers
        os.kill(workers[0], signal.SIGKILL)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    # the killed worker's helper, in a session of its own, ends that worker's run by
    # itself (FINISHED if the run had sent its end, else KILLED): wait until it has
    deadline = time.monotonic() + 60
    while _helpers_under(tmp_path):
        assert time.monotonic() < deadline, "a tracking helper outlived its sweep by 60 s"
        time.sleep(0.1)
    assert proc.returncode == 1, err
    assert "Traceback" not in err, err
    lines = err.strip().splitlines()
    assert ("error: a worker process of the sweep died (exit codes {SIGKILL(-9)}), so the "
            "launcher stopped the sweep; the jobs that finished are stored") in lines, err
    m = re.match(r"sweep \S+: interrupted after (\d+) of 10 jobs finished; parent run \w+ "
                 r"and \d+ unfinished job runs ended as KILLED; the same command with "
                 r"resume=true runs the jobs that did not finish$", lines[-1])
    assert m, err
    c, parent, children = runs_of(uri, "hcnm-mixed")
    assert parent.info.status == "KILLED"
    assert not [r for r in children.values() if r.info.status == "RUNNING"]
    finished = {n: r for n, r in children.items() if r.info.status == "FINISHED"}
    # the line counts what the store held when the sweep stopped; the killed worker's
    # helper may have ended one more run FINISHED since
    assert 3 <= int(m.group(1)) <= len(finished) <= int(m.group(1)) + 1 < 10
    for r in finished.values():  # its learning rounds, then its evaluation round
        assert [m.step for m in c.get_metric_history(r.info.run_id, "round/success")] == [1, 2]
        assert [m.step for m in c.get_metric_history(r.info.run_id, "eval/success")] == [3]

    p = subprocess.run([*args, "resume=true", "hydra.sweep.dir=again"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert f"all 10 jobs finished ({len(finished)} skipped by resume)" in p.stderr
    exp = c.get_experiment_by_name("hcnm-mixed")
    done = [r for r in c.search_runs([exp.experiment_id], max_results=1000)
            if r.info.status == "FINISHED" and "job_num" in r.data.tags]
    assert sorted(int(r.data.params["seed"]) for r in done) == list(range(10))  # once each


def test_failing_jobs_are_failed_runs_and_the_sweep_goes_on(tmp_path, store_at):
    uri = store_at(tmp_path / "mlflow.db")
    a_list = tmp_path / "not-a-state.json"
    a_list.write_text("[1, 2, 3]")
    # (null, 2) runs; max_rounds=0 is a config error (before the run exists); JSON that is
    # not a learner state is an error found after the run started (when the learner is
    # built)
    p = sweep(tmp_path, f"learner.init_from=null,{a_list}", "max_rounds=2,0",
              "sim.round_time_limit_s=60", f"tracking.uri={uri}")
    assert p.returncode == 1, p.stderr
    last = p.stderr.strip().splitlines()[-1]
    assert "3 of 4 jobs failed" in last and "failed_jobs.txt" in last, p.stderr
    assert progress_lines(p.stderr)[-1] == (4, 4, 3), p.stderr  # failures so far
    listing = (tmp_path / "sweep" / "failed_jobs.txt").read_text().splitlines()
    assert len(listing) == 1 + 3
    c, parent, children = runs_of(uri, "hcnm-mixed")
    assert parent.info.status == "FAILED" and parent.data.metrics["sweep/failed"] == 3
    status = {n: r.info.status for n, r in children.items()}
    assert status == {"0": "FINISHED", "1": "FAILED", "2": "FAILED", "3": "FAILED"}
    for n in ("1", "2", "3"):
        r = children[n]
        assert r.data.tags["mlflow.parentRunId"] == parent.info.run_id
        arts = {a.path for a in c.list_artifacts(r.info.run_id)}
        assert "error.txt" in arts, n
        text = Path(c.download_artifacts(r.info.run_id, "error.txt", str(tmp_path / n)))
        assert "Traceback" in text.read_text()
    err = Path(c.download_artifacts(children["2"].info.run_id, "error.txt",
                                    str(tmp_path / "e2"))).read_text()
    assert "learner.init_from" in err and "holds an array, not an object" in err
    assert [s for s, _ in history(c, children["0"].info.run_id, "round/success")] == [1, 2]


@pytest.mark.slow
def test_ray_launcher_local_instance(tmp_path, store_at):
    pytest.importorskip("ray", reason="ray is not installed (pip install 'hcnm-lab[ray]')")
    pytest.importorskip("hydra_plugins.hydra_ray_launcher",
                        reason="hydra-ray-launcher is not installed (pip install 'hcnm-lab[ray]')")
    uri = store_at(tmp_path / "mlflow.db")
    p = sweep(tmp_path, "hydra/launcher=ray", "+hydra.launcher.ray.init.num_cpus=2",
              "+hydra.launcher.ray.init.include_dashboard=false", "seed=0,1", *SHORT,
              f"tracking.uri={uri}", timeout=600)
    assert p.returncode == 0, p.stderr
    assert_two_nested_seeds(uri)


def assert_two_nested_seeds(uri: str) -> None:
    """Seeds 0 and 1 finished, nested under the sweep's parent, every round logged."""
    c, parent, children = runs_of(uri, "hcnm-mixed")
    assert sorted(children) == ["0", "1"]
    for r in children.values():
        assert r.info.status == "FINISHED"
        assert r.data.tags["mlflow.parentRunId"] == parent.info.run_id
        assert [s for s, _ in history(c, r.info.run_id, "round/success")] == [1, 2]


@pytest.mark.slow
def test_submitit_local_launcher(tmp_path, store_at):
    """The SLURM route's launcher (hydra-submitit-launcher), run locally without SLURM."""
    pytest.importorskip("hydra_plugins.hydra_submitit_launcher",
                        reason="hydra-submitit-launcher is not installed "
                               "(pip install 'hcnm-lab[slurm]')")
    uri = store_at(tmp_path / "mlflow.db")
    p = sweep(tmp_path, "hydra/launcher=submitit_local", "hydra.launcher.timeout_min=10",
              "seed=0,1", *SHORT, f"tracking.uri={uri}", timeout=600)
    assert p.returncode == 0, p.stderr
    assert_two_nested_seeds(uri)


def test_covering_checks_every_swept_value_once():
    from hydra_plugins.hcnm_lab_sweeper.covering_sweeper import covering

    batch = [[f"learner={le}", f"env={e}", f"seed={s}"] for le in ("hcnm", "cnm", "hrlm")
             for e in ("static", "mixed") for s in range(4)]
    chosen = covering(batch)
    assert {o for job in chosen for o in job} == {o for job in batch for o in job}
    # seeds 0-3, then the first job with mixed, with cnm, with hrlm: 7 of 24
    assert chosen[0] == batch[0] and len(chosen) == 7
    assert covering([]) == [] and covering([["a=1"], ["a=1"]]) == [["a=1"]]


def test_a_bad_swept_value_fails_the_sweep_before_any_job(tmp_path):
    """The covering check composes a job with each swept value: an unknown scene stops
    the sweep in one line, and no job ran."""
    r = sweep(tmp_path, "tracking=none", *SHORT, "env=static,no_such_scene", "seed=0,1")
    assert r.returncode != 0
    assert "no_such_scene" in r.stderr
    assert not list(tmp_path.glob("sweep/*/.hydra")) and not list(tmp_path.glob("sweep/*/*.txt"))
