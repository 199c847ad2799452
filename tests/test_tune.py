"""The tuner: its objective, its seed guard, a real (tiny) Optuna study with its journal,
MLflow records and written config, and resuming."""

import json
import math

import pytest
from omegaconf import OmegaConf

from hcnm_lab.tune import ROOT, flat_point, flat_space, main, objective, override
from hcnm_lab.tune_workers import ENV_WORKER

#: Every test here starts processes (runs, sweeps, servers, a browser) or reads many
#: runs back: the full suite only, not the fast tier (-m "not slow").
pytestmark = pytest.mark.slow

TINY = ["tune.trials=2", "tune.seeds.count=2", "tune.scenes=[static]", "tune.jobs=1",
        "tune.sampler.startup_trials=1", "tune.pruner.name=none",
        "max_rounds=1", "eval_rounds=0", "sim.round_time_limit_s=20"]


def row(scene, rnd, t=100.0, limit=3000.0):
    return {"scene": scene, "converged_round": rnd, "convergence_time_s": t,
            "time_limit_s": limit}


def test_one_more_converged_run_beats_any_gain_in_time():
    slow = [row("a", 5, 2999.0), row("a", 5, 2999.0), row("b", 5, 2999.0),
            row("b", math.nan, math.nan)]
    fast_but_fewer = [row("a", 1, 1.0), row("a", 1, 1.0), row("b", math.nan, math.nan),
                      row("b", math.nan, math.nan)]
    assert objective(slow) > objective(fast_but_fewer)
    # equal shares: the sooner converged wins
    assert objective([row("a", 2, 50.0)]) > objective([row("a", 2, 60.0)])
    # the share is averaged per scene, so each scene weighs the same
    assert objective([row("a", 1), row("b", math.nan, math.nan), row("b", 1)]) == \
        pytest.approx(0.75 - (100 / 3000 * 2 + 1) / 3 / 4)


def test_tuner_refuses_seeds_that_reported_numbers_use(capsys):
    assert main(["learner=hcnm", "tune.seeds.first=8000", *TINY]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: tune: seeds 8000-8001 are not tuning seeds")
    assert "\n" not in err


def test_bench_refuses_tuning_seeds():
    from hcnm_lab.bench import main as bench

    with pytest.raises(SystemExit, match="seeds 100000-100001 are tuning seeds"):
        bench(["learning", "--seeds", "2", "--seed-offset", "100000", "--scenes", "static"])


@pytest.mark.parametrize(("argv", "says"), [
    (["tune.trials=2"], "say which learner to tune"),
    (["learner=nosuch"], "learner=nosuch"),
    (["learner=hcnm", "seed=3"], "seed is the tuner's to set; remove it (or set tune.seeds)"),
    (["learner=hcnm", "tracking=none"], "(or set tracking.uri for where the trials go, or "
                                        "tracking.name=none)"),
    (["learner=hcnm", "search.space.kb_t0.low=-1"], "search.space.kb_t0"),
    (["learner=hcnm", "learner.t_min=abc"], "tune: env=static learner=hcnm: learner.t_min"),
])
def test_bad_tuner_input_is_one_line(capsys, argv, says):
    assert main([*argv, *TINY]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error:") and says in err and "\n" not in err


@pytest.mark.slow
def test_a_study_logs_every_trial_writes_its_best_and_resumes(tmp_path, capsys, store_at):
    import optuna
    from mlflow.tracking import MlflowClient
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    uri = store_at(tmp_path / "mlflow.db")
    args = ["learner=hcnm", f"tune.dir={tmp_path}", f"tune.write={tmp_path / 'tuned'}",
            f"tracking.uri={uri}", *TINY]
    assert main(args) == 0
    journal = tmp_path / "hcnm.jsonl"
    storage = JournalStorage(JournalFileBackend(str(journal)))
    study = optuna.load_study(study_name="hcnm", storage=storage)
    assert [t.state.name for t in study.trials] == ["COMPLETE", "COMPLETE"]
    # the first trial is the declared starting point: the paper's literal schedule
    assert study.trials[0].params["steps_per_temperature"] == 1
    written = (tmp_path / "tuned" / "hcnm.yaml").read_text()
    best = study.best_trial
    assert f"steps_per_temperature: {best.params['steps_per_temperature']}" in written
    c = MlflowClient(tracking_uri=uri)
    exp = c.get_experiment_by_name("tune")
    runs = c.search_runs([exp.experiment_id])
    parent = [r for r in runs if r.data.tags.get("kind") == "tune-study"]
    trials = [r for r in runs if r.data.tags.get("kind") == "tune-trial"]
    assert len(parent) == 1 and len(trials) == 2
    assert {r.data.tags["mlflow.parentRunId"] for r in trials} == {parent[0].info.run_id}
    assert all(r.info.status == "FINISHED" for r in runs)
    # a session killed mid-trial leaves it RUNNING: the next one fails it, tries its
    # values again, and the budget counts it once
    study.ask()
    capsys.readouterr()
    assert main([*args, "tune.trials=3"]) == 0
    assert "cut short" in capsys.readouterr().err
    study = optuna.load_study(study_name="hcnm", storage=storage)
    states = [t.state.name for t in study.trials]
    assert states.count("COMPLETE") == 3 and states.count("FAIL") == 1
    # validation replays the best trial and the starting points on other seeds; with
    # runs this short none converges, so nothing beats the reference (trial 0)
    assert main([*args, "tune.trials=3", "--validate", "tune.validation.top=1",
                 "tune.validation.seeds.count=2"]) == 0
    study = optuna.load_study(study_name="hcnm", storage=storage)
    assert {"0", "1"} <= set(study.user_attrs["validation"])
    written = (tmp_path / "tuned" / "hcnm.yaml").read_text()
    assert "trial 0 of 3, the reference (trial 0)" in written
    assert "steps_per_temperature: 1\n" in written
    # the finished, validated study asked again is read, not written: its journal (a
    # file kept in git) stays as it was, byte for byte
    before = journal.read_bytes()
    assert main([*args, "tune.trials=3", "--validate", "tune.validation.top=1",
                 "tune.validation.seeds.count=2"]) == 0
    assert journal.read_bytes() == before
    # resumed beside another store (a new session's), where the parent run is not:
    # a new parent run, said in one line, and the study goes on
    other = store_at(tmp_path / "other.db")
    assert main([*args, "tune.trials=3", f"tracking.uri={other}"]) == 0
    assert "is not in" in capsys.readouterr().err
    runs = MlflowClient(tracking_uri=other).search_runs(
        [MlflowClient(tracking_uri=other).get_experiment_by_name("tune").experiment_id])
    assert [r.data.tags.get("kind") for r in runs] == ["tune-study"]
    # the same journal with another setup is refused, in one line
    assert main([*args, "tune.seeds.count=3"]) == 2
    assert "holds a study with another setup (differs in seeds)" in capsys.readouterr().err


def test_a_record_cut_short_in_the_journal_is_set_aside_and_the_study_goes_on(
        tmp_path, capsys):
    """A full disk or a kill while Optuna appends a record leaves the journal ending in
    part of a line. Optuna alone resumes past it, but its next append joins the two: that
    trial fails inside Optuna and the journal can no longer be read. The tuner sets the
    part aside (``<journal>.torn``) and the study resumes from the records before it."""
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    args = ["learner=hcnm", f"tune.dir={tmp_path}", "tune.write=null",
            "tracking.name=none", *TINY]
    assert main(args) == 0
    journal = tmp_path / "hcnm.jsonl"
    whole = journal.read_bytes()
    last = whole.rstrip(b"\n").rfind(b"\n") + 1  # where the last record begins
    part = whole[last:last + (len(whole) - last) // 2]
    journal.write_bytes(whole[:last] + part)  # the last record cut off half-way
    capsys.readouterr()
    assert main([*args, "tune.trials=3"]) == 0
    err = capsys.readouterr().err
    assert f"its {len(part)} bytes are kept in {journal}.torn" in err, err
    assert (tmp_path / "hcnm.jsonl.torn").read_bytes() == part
    study = optuna.load_study(study_name="hcnm", storage=JournalStorage(
        JournalFileBackend(str(journal))))  # readable whole: every line decodes
    assert [t.state.name for t in study.trials].count("COMPLETE") == 3
    assert journal.read_bytes().endswith(b"\n")
    assert main([*args, "tune.trials=3"]) == 0  # a whole journal: nothing more set aside
    assert "cut short" not in capsys.readouterr().err
    assert (tmp_path / "hcnm.jsonl.torn").read_bytes() == part


def test_a_study_on_a_disk_that_fills_up_stops_in_one_line_and_resumes_with_room(
        tmp_path, request):
    """A real full disk (an 8 KiB tmpfs for the journal) stops the study in one line,
    exit 1, part-way through a record; with room again the same command sets that
    part aside, tries the trial cut short again, and completes the budget. (Without the
    set-aside the resumed study failed in Optuna: the previous test.)"""
    import subprocess
    import sys

    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    from hcnm_lab.testing import resize, small_disk

    d = small_disk(tmp_path / "disk", "8k", request)
    cmd = [sys.executable, "-m", "hcnm_lab.tune", "learner=hcnm", f"tune.dir={d}",
           "tune.write=null", "tracking.name=none", *TINY, "tune.trials=6"]
    full = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True)
    assert full.returncode == 1, full.stderr
    last = full.stderr.strip().splitlines()[-1]
    assert last.startswith("error: tune: a file could not be written (No space left on "
                           "device)") and "run the same command to resume" in last, full.stderr
    assert "Traceback" not in full.stderr
    # almost always a record cut short (unless the disk filled at a record's end)
    torn = not (d / "hcnm.jsonl").read_bytes().endswith(b"\n")
    resize(d, "1m")
    again = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True)
    assert again.returncode == 0, again.stderr
    assert (f"kept in {d / 'hcnm.jsonl.torn'}" in again.stderr) == torn, again.stderr
    study = optuna.load_study(study_name="hcnm", storage=JournalStorage(
        JournalFileBackend(str(d / "hcnm.jsonl"))))
    assert [t.state.name for t in study.trials].count("COMPLETE") == 6


def test_a_study_whose_runs_changed_under_it_is_refused(tmp_path, capsys):
    """The journal keeps a digest of the runs' config outside the searched keys: a
    default changed since the study began (a learner's sensing thresholds) refuses the
    resume in one line; a journal from before the digest resumes and says it cannot
    tell."""
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    args = ["learner=hcnm", f"tune.dir={tmp_path}", "tune.write=null",
            "tracking.name=none", *TINY]
    assert main(args) == 0
    assert main(args) == 0  # the same setup resumes
    study = optuna.load_study(study_name="hcnm", storage=JournalStorage(
        JournalFileBackend(str(tmp_path / "hcnm.jsonl"))))
    setup = study.user_attrs["setup"]
    assert len(setup["base"]) == 16
    study.set_user_attr("setup", {**setup, "base": "0" * 16})
    capsys.readouterr()
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert "differs in base" in err and "a default changed" in err and "\n" not in err
    study.set_user_attr("setup", {k: v for k, v in setup.items() if k != "base"})
    assert main(args) == 0
    assert "does not record its runs' base config" in capsys.readouterr().err


def test_a_space_nests_whole_config_keys_under_their_groups():
    space = flat_space({"kb_t0": {"low": 1.0, "high": 2.0},
                        "subtasks": {"d_near_static": {"low": 0.3, "high": 1.2}}})
    assert space == {"kb_t0": {"low": 1.0, "high": 2.0},
                     "subtasks.d_near_static": {"low": 0.3, "high": 1.2}}
    assert flat_point({"kb_t0": 3.0, "subtasks": {"d_near_static": 0.9}}) == \
        {"kb_t0": 3.0, "subtasks.d_near_static": 0.9}
    assert override("kb_t0", 3.0) == "learner.kb_t0=3.0"
    assert override("subtasks.d_near_static", 0.9) == "subtasks.d_near_static=0.9"


def test_a_space_key_the_config_lacks_is_one_line(capsys):
    assert main(["learner=hcnm", "search=sensing", "+search.space.subtasks.nosuch.low=0.1",
                 "+search.space.subtasks.nosuch.high=0.2", "search.enqueue=[]", *TINY]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: search.space.subtasks.nosuch: subtasks.nosuch is not a "
                          "config key"), err
    assert "\n" not in err


@pytest.mark.slow
def test_the_sensing_space_sets_its_keys_in_every_run_and_writes_its_group(tmp_path, capsys):
    """search=sensing: its own journal; its values reach each run's config (a range the
    config refuses fails the trial, naming the key); the chosen values are written as a
    subtasks config (search.write), or with no place to write them only reported."""
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    base = ["learner=hrlm", "search=sensing", f"tune.write={tmp_path / 'tuned'}",
            "tracking.name=none", *TINY]
    assert main([*base, f"tune.dir={tmp_path / 'ok'}", "search.write=null"]) == 0
    study = optuna.load_study(study_name="hrlm-sensing", storage=JournalStorage(
        JournalFileBackend(str(tmp_path / "ok" / "hrlm-sensing.jsonl"))))
    assert [t.params for t in study.trials] == [
        {"subtasks.d_near_static": 0.9, "subtasks.d_near_dynamic": 0.9},
        {"subtasks.d_near_static": 0.5, "subtasks.d_near_dynamic": 1.5}]
    assert not (tmp_path / "tuned").exists()
    said = capsys.readouterr().err
    assert "tune: hrlm-sensing: chosen trial " in said and "(not written" in said
    # with a place to write (conf/search/sensing.yaml declares conf/subtasks/tuned), the
    # chosen trial's values go there as keys of subtasks, for that learner's runs
    best = study.best_trial.params
    assert main([*base, f"tune.dir={tmp_path / 'ok'}",
                 f"search.write={tmp_path / 'subtasks'}"]) == 0
    written = OmegaConf.load(tmp_path / "subtasks" / "hrlm.yaml")
    assert dict(written) == {"d_near_static": best["subtasks.d_near_static"],
                             "d_near_dynamic": best["subtasks.d_near_dynamic"]}
    assert "search=sensing: trial " in (tmp_path / "subtasks" / "hrlm.yaml").read_text()
    assert not (tmp_path / "tuned").exists()
    assert main([*base, f"tune.dir={tmp_path / 'bad'}", "search.enqueue=[]",
                 "search.space.subtasks.d_near_static.low=-0.9",
                 "search.space.subtasks.d_near_static.high=-0.1"]) == 0
    study = optuna.load_study(study_name="hrlm-sensing", storage=JournalStorage(
        JournalFileBackend(str(tmp_path / "bad" / "hrlm-sensing.jsonl"))))
    assert [t.state.name for t in study.trials] == ["FAIL", "FAIL"]
    assert all("subtasks.d_near_static" in t.user_attrs["error"] for t in study.trials)


def test_each_learner_runs_the_sensing_thresholds_its_study_wrote():
    """conf/subtasks/tuned/<learner>.yaml (the sensing study's choice) is merged into
    the signed and paper_binary rules for that learner only; a learner without one, a
    plugin's rules and a command-line value are left alone."""
    from hcnm_lab.config.composition import compose

    tuned = ROOT / "conf" / "subtasks" / "tuned"
    for learner in ("hcnm", "hrlm", "cnm"):
        mine = OmegaConf.load(tuned / f"{learner}.yaml")
        for rules in ("signed", "paper_binary"):
            got = compose([f"learner={learner}", f"subtasks={rules}"]).subtasks
            assert (got.d_near_static, got.d_near_dynamic) == \
                (mine.d_near_static, mine.d_near_dynamic), (learner, rules)
    hand = OmegaConf.load(ROOT / "conf" / "subtasks" / "signed.yaml")
    got = compose(["learner=potential_field"]).subtasks
    assert (got.d_near_static, got.d_near_dynamic) == (hand.d_near_static, hand.d_near_dynamic)
    assert compose(["learner=hcnm", "subtasks=pond"]).subtasks.get("d_near_static") is None
    paper = compose(["learner=hcnm", "subtasks.d_near_static=null"]).subtasks
    assert paper.d_near_static is None
    assert paper.d_near_dynamic == OmegaConf.load(tuned / "hcnm.yaml").d_near_dynamic


def test_each_learner_runs_the_error_weights_its_study_wrote(tmp_path):
    """conf/orientation/tuned/<learner>.yaml (what search=orientation writes; a plugin's
    on its own search path) is merged into the orientation for that learner only, under a
    command-line value; a learner without one runs docs/model.md §4's starting values
    (conf/orientation/eq5.yaml), and '~orientation/tuned@orientation' runs them for any."""
    from hcnm_lab.config.composition import compose

    spec = OmegaConf.load(ROOT / "conf" / "orientation" / "eq5.yaml")
    weights = ("w_head", "w_obs", "w_danger")
    for learner in ("hcnm", "hrlm", "cnm"):
        mine = OmegaConf.load(ROOT / "conf" / "orientation" / "tuned" / f"{learner}.yaml")
        got = compose([f"learner={learner}"]).orientation
        assert [got[k] for k in weights] == [mine[k] for k in weights], learner
        assert got.gamma == spec.gamma and got.zeta == spec.zeta
        literal = compose([f"learner={learner}", "~orientation/tuned@orientation"]).orientation
        assert [literal[k] for k in weights] == [spec[k] for k in weights], learner
    assert [compose(["learner=potential_field"]).orientation[k] for k in weights] == \
        [spec[k] for k in weights]
    plugin = tmp_path / "orientation" / "tuned"
    plugin.mkdir(parents=True)
    (plugin / "potential_field.yaml").write_text("w_obs: 0.9\nw_danger: 0.2\n")
    where = f"hydra.searchpath=[file://{tmp_path}]"
    got = compose(["learner=potential_field", where]).orientation
    assert [got[k] for k in weights] == [spec.w_head, 0.9, 0.2]
    assert compose(["learner=potential_field", where, "orientation.w_obs=0.4"]
                   ).orientation.w_obs == 0.4
    got = compose(["learner=hcnm", where]).orientation
    assert got.w_obs == OmegaConf.load(ROOT / "conf" / "orientation" / "tuned" / "hcnm.yaml").w_obs


@pytest.mark.slow
def test_the_orientation_space_writes_its_weights_as_an_orientation_config(tmp_path):
    """search=orientation tries its two starting points first (docs/model.md §4's weights, then
    w_obs 1.0) in its own journal, and writes the chosen trial's weights as keys of
    orientation (conf/search/orientation.yaml's write)."""
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    assert main(["learner=hcnm", "search=orientation", f"tune.dir={tmp_path}",
                 f"search.write={tmp_path / 'orientation'}", "tracking.name=none",
                 *TINY]) == 0
    study = optuna.load_study(study_name="hcnm-orientation", storage=JournalStorage(
        JournalFileBackend(str(tmp_path / "hcnm-orientation.jsonl"))))
    assert [t.params for t in study.trials] == [
        {"orientation.w_head": 0.3, "orientation.w_obs": w_obs, "orientation.w_danger": 0.5}
        for w_obs in (0.3, 1.0)]
    written = OmegaConf.load(tmp_path / "orientation" / "hcnm.yaml")
    best = study.best_trial.params
    assert dict(written) == {k.split(".")[1]: v for k, v in best.items()}


def test_a_config_error_from_a_worker_process_reaches_the_parent_whole():
    import pickle

    from hcnm_lab.core.errors import ConfigError

    e = pickle.loads(pickle.dumps(ConfigError("learner.eval_policy", "must be 'final'")))
    assert isinstance(e, ConfigError) and e.key == "learner.eval_policy"
    assert str(e) == "learner.eval_policy: must be 'final'"


def test_workers_share_one_study_through_its_journal_on_a_launcher(tmp_path, store_at):
    """``tune.workers=2``: two workers, the jobs of one Hydra multirun (joblib here; Ray
    and submitit take the same command with their launcher), ask trials of the one
    journal until the budget is claimed; the tuner then validates and writes as alone.
    Every trial of the budget is done once, each on a worker it names, under the
    study's one MLflow parent run, and none is left running."""
    import subprocess
    import sys

    import optuna
    from mlflow.tracking import MlflowClient

    uri = store_at(tmp_path / "mlflow.db")
    argv = ["learner=hrlm", *[a for a in TINY if not a.startswith("tune.trials")],
            "tune.trials=4", "tune.workers=2", f"tune.dir={tmp_path / 'j'}",
            f"tune.write={tmp_path / 'w'}", f"tracking.uri={uri}"]
    p = subprocess.run([sys.executable, "-m", "hcnm_lab.tune", *argv, "--validate",
                        "tune.validation.top=1", "tune.validation.seeds.count=2"],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
    assert "hrlm: 2 workers share the study (hydra/launcher=joblib)" in p.stderr
    lines = [ln for ln in p.stderr.splitlines() if " on worker " in ln]
    assert len(lines) == 4 and {ln.split(" on worker ")[1][0] for ln in lines} <= {"0", "1"}
    storage = optuna.storages.JournalStorage(
        optuna.storages.journal.JournalFileBackend(str(tmp_path / "j" / "hrlm.jsonl")))
    study = optuna.load_study(study_name="hrlm", storage=storage)
    states = [t.state.name for t in study.trials]
    assert states.count("COMPLETE") == 4 and "RUNNING" not in states, states
    assert "validation" in study.user_attrs
    assert (tmp_path / "w" / "hrlm.yaml").is_file()
    c = MlflowClient(uri)
    exp = c.get_experiment_by_name("tune")
    runs = c.search_runs([exp.experiment_id])
    [parent] = [r for r in runs if r.data.tags.get("kind") == "tune-study"]
    trials = [r for r in runs if r.data.tags.get("kind") == "tune-trial"]
    assert sorted(int(r.data.params["trial"]) for r in trials) == [0, 1, 2, 3]
    assert {r.data.tags["mlflow.parentRunId"] for r in trials} == {parent.info.run_id}
    assert {r.data.tags["worker"] for r in trials} <= {"0", "1"}


def test_a_worker_stops_when_the_budget_is_claimed_by_trials_running_elsewhere(tmp_path):
    """A worker counts the trials another worker is running: with the budget's last
    trial running elsewhere, it asks for none."""
    from hcnm_lab.tune import _study, suggest

    study_, tune, _ = _study(["learner=hcnm", *TINY, f"tune.dir={tmp_path}"])
    study = study_.open()
    first = study.ask()  # trial 0 (the enqueued point), running "elsewhere"
    suggest(first, study_.space)
    study.tell(first, 0.5)
    second = study.ask()  # trial 1: running, not done
    suggest(second, study_.space)
    assert study_.budget_used(study) == 1 and study_.budget_claimed(study) == 2
    assert study_.budget_claimed(study) >= tune["trials"]  # so a worker asks nothing more
    study.tell(second, 0.4)
    assert study_.budget_used(study) == study_.budget_claimed(study) == 2


def test_each_worker_draws_its_own_values(tmp_path, monkeypatch):
    """Worker k samples from the sampler's seed + k: two workers asking at once draw two
    trials, not the same one twice (with one seed they did)."""
    from hcnm_lab.tune import _study, suggest

    argv = ["learner=hcnm", *TINY, "tune.sampler.startup_trials=10", "tune.trials=6",
            "tune.workers=2", f"tune.dir={tmp_path}"]
    first, _, _ = _study(argv)
    study = first.open()
    for _ in first.enqueue:  # the starting points, done
        study.tell(study.ask(), 0.5)
    asked = []
    for k in (0, 1):
        monkeypatch.setenv(ENV_WORKER, str(k))
        worker, _, _ = _study(argv)
        worker.worker = k
        asked.append(suggest(worker.join().ask(), worker.space))
    assert asked[0] != asked[1], asked


def test_a_resumed_study_draws_values_the_first_session_did_not(tmp_path):
    """A seeded sampler starts its random draws anew in each process: a session resuming
    a study drew the first session's values again (a PPO study's trials 6-8 replayed
    trials 1-3). Each session that finds trials asked samples from a seed of its own."""
    from hcnm_lab.tune import _study, suggest

    argv = ["learner=hcnm", *TINY, "tune.sampler.startup_trials=10", "tune.trials=8",
            f"tune.dir={tmp_path}"]
    first, _, _ = _study(argv)
    study = first.open()
    drawn = []
    for _ in range(len(first.enqueue) + 2):  # the starting points, then two random draws
        t = study.ask()
        drawn.append(suggest(t, first.space))
        study.tell(t, 0.5)
    for _ in range(2):  # two more sessions, a trial each
        again, _, _ = _study(argv)
        t = (study := again.open()).ask()
        drawn.append(suggest(t, again.space))
        study.tell(t, 0.5)
    assert len({json.dumps(d, sort_keys=True) for d in drawn}) == len(drawn), drawn
    # a new study still begins from seed + worker: the first session's draws, again
    fresh, _, _ = _study([*argv[:-1], f"tune.dir={tmp_path / 'fresh'}"])
    study = fresh.open()
    assert [suggest(study.ask(), fresh.space) for _ in drawn[:len(fresh.enqueue) + 2]] \
        == drawn[:len(fresh.enqueue) + 2]


def test_a_replay_of_counted_values_does_not_count_against_the_budget(tmp_path):
    from hcnm_lab.tune import _study, suggest

    st, _, _ = _study(["learner=hcnm", *TINY, "tune.trials=3", f"tune.dir={tmp_path}"])
    study = st.open()

    def played(value: float) -> object:
        t = study.ask()
        suggest(t, st.space)
        study.tell(t, value)
        return study.trials[t.number]

    first, second = played(0.5), played(0.4)  # the two starting points
    study.enqueue_trial(first.params)  # the first's values, asked again ...
    replay = played(0.9)
    assert replay.params == first.params
    counted = [first.number, second.number]
    assert [t.number for t in st.budget(study)] == counted  # ... count once
    assert st.best(study).number == first.number  # and the replay's score chooses nothing
    from hcnm_lab.tune import trials_markdown

    shown = trials_markdown(study, st.space, {t.number for t in st.budget(study)}, {})
    assert f"complete, a replay of trial {first.number} (not counted) |" in shown
    other = played(0.1)
    assert [t.number for t in st.budget(study)] == [*counted, other.number]


def test_a_replay_cut_short_is_not_tried_again(tmp_path, capsys):
    import optuna

    from hcnm_lab.tune import _study, suggest

    argv = ["learner=hcnm", *TINY, "tune.trials=3", f"tune.dir={tmp_path}"]
    st, _, _ = _study(argv)
    study = st.open()
    for _ in st.enqueue:  # the starting points, done
        suggest(done := study.ask(), st.space)
        study.tell(done, 0.5)
    study.enqueue_trial(done.params)
    suggest(running := study.ask(), st.space)  # a replay, left running (a killed session)
    assert running.params == done.params
    again, _, _ = _study(argv)
    study = again.open()
    assert (f"trial {running.number} was cut short; its values are those of a trial done"
            in capsys.readouterr().err)
    assert not study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.WAITING,))


def test_a_trial_process_killed_is_one_line_and_the_study_resumes(tmp_path):
    """SIGKILL to the process running the trials (as the kernel's OOM killer would): the
    tuner exits 1 with one line, no traceback, and the same command goes on from the
    journal, trying the trial that was cut short again."""
    import os
    import re
    import signal
    import subprocess
    import sys
    import time

    from test_sweep import _children

    def tune(trials: int) -> list[str]:
        return [sys.executable, "-m", "hcnm_lab.tune", "learner=hcnm", *TINY,
                f"tune.trials={trials}", "tune.scenes=[utrap]", "tune.seeds.count=20",
                "max_rounds=10", "sim.round_time_limit_s=300", f"tune.dir={tmp_path}",
                "tune.write=null", "tracking.name=none"]

    journal = tmp_path / "hcnm.jsonl"
    proc = subprocess.Popen(tune(500), cwd=tmp_path, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not (journal.exists() and re.search(r'"op_code":6,.*"state":1\b',
                                                   journal.read_text())):
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.05)  # a trial has ended: the next is running
        pool = _children(proc.pid, "")  # the process pool's worker (tune.jobs=1)
        assert pool, "no process runs the trials"
        os.kill(pool[0], signal.SIGKILL)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 1, err
    assert "Traceback" not in err, err
    errors = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert errors == [err.strip().splitlines()[-1]], err
    assert errors[0].startswith("error: tune: a process running the study's trials died")
    done = err.count("complete objective")
    again = subprocess.run(tune(done + 1), cwd=tmp_path, capture_output=True, text=True,
                           timeout=300)
    assert again.returncode == 0, again.stderr
    assert "was cut short; trying its values again" in again.stderr
