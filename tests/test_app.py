"""The Hydra app: help, a run from the command line, and one-line errors for bad input."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from hcnm_lab.app import run
from hcnm_lab.config.settings import settings_from
from hcnm_lab.core.errors import ConfigError

QUICK = ["max_rounds=1", "eval_rounds=0", "sim.round_time_limit_s=5", "tracking=none"]


def cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "HYDRA_FULL_ERROR": "0"}
    return subprocess.run([sys.executable, "-m", "hcnm_lab", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120)


@pytest.mark.slow
def test_help_lists_the_config_groups_within_one_screen(tmp_path):
    """--help: the commands to type first, every group with its options and the common
    keys, in at most 40 lines of a 100-column terminal; the whole config is --cfg job."""
    import math

    out = cli("--help", cwd=tmp_path)
    assert out.returncode == 0
    for group in ("env:", "subtasks:", "behaviours:", "robot:", "learner:", "tracking:",
                  "experiment:"):
        assert group in out.stdout
    for option in ("mixed", "hcnm", "hrlm", "table1", "paper_binary"):
        assert option in out.stdout
    for key in ("seed=", "max_rounds=", "tracking.uri=", "--cfg job"):
        assert key in out.stdout
    lines = out.stdout.rstrip("\n").splitlines()
    assert sum(max(1, math.ceil(len(ln) / 100)) for ln in lines) <= 40, len(lines)
    assert "kb_t0" not in out.stdout  # the config dump is not in it
    # groups a run is not chosen by: nested ones the configs include, the tuner's own
    listed = {ln.split(":")[0] for ln in lines if ": " in ln and not ln.startswith(" ")}
    assert {"env", "learner", "tracking", "robot"} <= listed
    assert not listed & {"learner/base", "learner/tuned", "orientation/tuned",
                         "subtasks/tuned", "search", "tune"}, listed
    assert "python -m hcnm_lab.tune" in out.stdout
    whole = cli("--cfg", "job", cwd=tmp_path)
    assert whole.returncode == 0 and "kb_t0:" in whole.stdout and "round_time_limit_s:" \
        in whole.stdout


@pytest.mark.slow
def test_plugins_listing(tmp_path):
    out = cli("plugins", cwd=tmp_path)
    assert out.returncode == 0
    learners = next(ln for ln in out.stdout.splitlines() if ln.strip().startswith("learner:"))
    assert all(n in learners for n in ("cnm", "hcnm", "hrlm"))


@pytest.mark.slow
def test_a_run_from_the_command_line(tmp_path):
    """The round table and the summary are the run's output, on stdout."""
    out = cli("env=static", "learner=hcnm", *QUICK[:-1], "tracking=console", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    rows = out.stdout.splitlines()
    assert rows[0].split()[:3] == ["round", "kind", "success"], out.stdout
    assert rows[1].split()[:2] == ["1", "learn"] and rows[2].startswith("summary:"), out.stdout
    assert "summary:" not in out.stderr


@pytest.mark.parametrize(("argv", "early"), [
    ([], True),
    (["env=static", "learner=cnm", "seed=3", "tracking.uri=http://127.0.0.1:5000"], True),
    (["tracking=mlflow", "tracking.background=true", "tracking.name=mlflow"], True),
    (["tracking=none"], False),
    (["tracking=console"], False),
    (["tracking.background=false"], False),
    (["tracking.name=console"], False),
    (["--help"], False),
    (["--cfg", "job"], False),
    (["--cfg=job"], False),
    (["-c", "job"], False),
    (["--info"], False),
    (["-m", "seed=1,2"], False),        # a sweep: its callback starts one where jobs run
    (["--multirun", "seed=1,2"], False),
    (["+experiment=paper"], False),    # may be a sweep (hydra.mode: MULTIRUN)
    (["hydra.mode=MULTIRUN"], False),
    (["hydra/launcher=joblib"], False),
])
def test_a_helper_is_started_before_composing_only_for_one_tracked_run(argv, early):
    from hcnm_lab.app import _run_tracks_in_background

    assert _run_tracks_in_background(argv) is early


def _processes_marked(marker: str) -> list[int]:
    """The pids of the live processes whose environment holds ``marker``."""
    found = []
    for d in Path("/proc").iterdir():
        try:
            if d.name.isdigit() and marker.encode() in (d / "environ").read_bytes():
                found.append(int(d.name))
        except OSError:
            continue
    return found


@pytest.mark.slow
def test_a_helper_started_for_a_run_that_never_came_is_killed_at_exit(tmp_path):
    """A bad key ends the process before any run: the helper started for the run is
    killed at exit, and none is left."""
    import time

    from hcnm_lab.testing import within

    marker = f"HCNM_TEST_MARK=early-helper-{os.getpid()}"
    env = {**os.environ, "HYDRA_FULL_ERROR": "0", marker.split("=")[0]: marker.split("=")[1]}
    out = subprocess.run([sys.executable, "-m", "hcnm_lab", "env=static", "nope=1"],
                         cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and out.stderr.startswith("error: nope: no such key"), out.stderr
    deadline = time.monotonic() + within(5)
    while _processes_marked(marker) and time.monotonic() < deadline:
        time.sleep(0.05)  # a killed helper is reaped by the kernel a moment later
    assert not _processes_marked(marker)
    assert not (tmp_path / "mlflow.db").exists()  # it never opened the store


BAD = [
    ("sim.dt=-0.1", "sim.dt", "positive"),
    ("sim.dt=abc", "sim.dt", "could not be converted"),
    ("+sim.bogus=1", "sim.bogus", "unknown key"),
    ("sim.recovery=teleport", "sim.recovery", "wait_clear"),
    ("robot.d_s=0.7", "subtasks.d_near_static", "greater than robot.d_s"),
    ("subtasks.d_near_dynamic=2.0", "subtasks.d_near_dynamic", "below subtasks.sensor_range"),
    ("subtasks.d_m=0.05", "subtasks.d_m", "greater than robot.d_s"),
    ("robot.radius=0", "robot.radius", "positive"),
    ("robot.speed=-1", "robot.speed", "positive"),
    ("learner.name=hcmn", "learner.name", "did you mean 'hcnm'"),
    ("learner.cooling=fast", "learner.cooling", "could not be converted"),
    ("subtasks.theta=round", "subtasks.theta", "signed"),
    ("subtasks.danger=fear", "subtasks.danger", "course"),
    ("subtasks.mover_side_deg=200", "subtasks.mover_side_deg", "180"),
    ("subtasks.side_deg=200", "subtasks.side_deg", "180"),
    ("env.obstacles.1.vertices=[[0,0],[1,1]]", "env.obstacles[1].vertices", "3"),
    ("env.goal={x:3.1,y:1.35}", "env.goal", "obstacle"),
]


@pytest.mark.parametrize(("override", "key", "fragment"), BAD)
def test_bad_input_names_the_key(cfg_for, override, key, fragment):
    with pytest.raises(ConfigError) as e:
        settings_from(cfg_for("env=static", override))
    assert e.value.key == key
    assert fragment in str(e.value) and "\n" not in str(e.value)


@pytest.mark.slow
@pytest.mark.parametrize("case", [BAD[0], BAD[2], BAD[10]], ids=lambda c: c[1])
def test_bad_input_on_the_command_line_is_one_line_and_exit_2(tmp_path, case):
    override, key, fragment = case
    out = cli("env=static", override, *QUICK, cwd=tmp_path)
    assert out.returncode == 2
    lines = [ln for ln in out.stderr.strip().splitlines() if ln.strip()]
    assert len(lines) == 1, out.stderr
    assert lines[0].startswith(f"error: {key}"), lines[0]
    assert fragment in lines[0]


@pytest.mark.slow
def test_an_option_missing_because_its_hydra_plugin_does_not_import_names_the_plugin(tmp_path):
    """Hydra skips a plugin module that fails to import (with its own warning), so the
    sweeper it registers is an unknown option: the error line says which module failed
    and why."""
    pkg = tmp_path / "site" / "hydra_plugins" / "broken_sweeper"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "broken.py").write_text("import no_such_module_for_this_test\n")
    env = {**os.environ, "PYTHONPATH": str(tmp_path / "site"), "HYDRA_FULL_ERROR": "0"}
    out = subprocess.run([sys.executable, "-m", "hcnm_lab", "-m", "hydra/sweeper=broken",
                          "seed=0,1", *QUICK], cwd=tmp_path, env=env, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 2
    last = out.stderr.strip().splitlines()[-1]
    assert last.startswith("error: hydra/sweeper=broken: unknown option 'broken'"), last
    assert last.endswith("failed to import: hydra_plugins.broken_sweeper.broken "
                         "(ModuleNotFoundError: No module named "
                         "'no_such_module_for_this_test')"), last


@pytest.mark.slow
def test_a_block_built_again_is_a_copy_and_a_bad_one_fails_every_time(cfg_for):
    """settings_from builds a block once per content in a process and copies it after
    (a sweep's jobs differ in a seed): no job shares, or sees, another's objects."""
    a = settings_from(cfg_for("env=static", "seed=1"))
    cooling, n_obstacles = a.learner.cooling, len(a.env.obstacles)
    a.learner.cooling = 0.5
    a.env.obstacles.clear()
    b = settings_from(cfg_for("env=static", "seed=2"))
    assert b.seed == 2 and b.learner.cooling == cooling and len(b.env.obstacles) == n_obstacles
    assert b.learner is not a.learner and b.env is not a.env
    assert settings_from(cfg_for("env=static", "learner.cooling=0.8")).learner.cooling == 0.8
    for _ in range(2):
        with pytest.raises(ConfigError, match=r"^learner.cooling: must be a number in \(0, 1\]"):
            settings_from(cfg_for("env=static", "learner.cooling=2"))


def test_a_scene_warning_is_said_for_every_job(cfg_for, capsys):
    """The scene's geometry is checked once per scene and body in a process; its warnings
    are printed for every job all the same."""
    cfg = cfg_for("env=static")
    gx, gy = cfg.env.goal.x, cfg.env.goal.y
    cfg.env.dynamic_obstacles = [{"path": [[gx, gy + 1.1], [gx, gy - 0.5]], "radius": 0.2,
                                  "name": "over_the_goal"}]
    for seed in (1, 2):
        cfg.seed = seed
        settings_from(cfg)
        warned = [ln for ln in capsys.readouterr().err.splitlines()
                  if ln.startswith("warning:") and "over_the_goal" in ln]
        assert len(warned) == 1, seed


def test_unknown_top_level_key(cfg_for):
    cfg = cfg_for("+bogus=1")
    with pytest.raises(ConfigError, match="bogus: unknown top-level key"):
        settings_from(cfg)


def test_unknown_behaviour_key(cfg_for):
    cfg = cfg_for("+behaviours.subtasks.static.0.speed=3")
    with pytest.raises(ConfigError, match=r"behaviours.subtasks.static\[0\].speed: unknown key"):
        settings_from(cfg)


@pytest.mark.parametrize("children", ["5", "true", "abc"])
def test_behaviour_children_that_are_not_a_list_are_one_line(cfg_for, children):
    """(A number or a flag here was a TypeError traceback.)"""
    cfg = cfg_for(f"behaviours.subtasks.static.0.children={children}")
    with pytest.raises(ConfigError) as err:
        settings_from(cfg)
    assert str(err.value) == ("behaviours.subtasks.static[0].children: must be a non-empty "
                              "list of behaviours")


def test_run_returns_the_summary(cfg_for):
    r = run(cfg_for("env=utrap", *QUICK))
    assert r.summary["run/rounds"] == 1 and len(r.rounds) == 1
    assert "rounds" not in r.summary and r.resumed_from is None


@pytest.mark.slow
def test_under_require_all_a_skipped_test_fails(pytester, monkeypatch):
    """CI sets HCNM_REQUIRE_ALL=1: a test that skips (a browser or mount rights missing)
    fails there, saying why it skipped; without the variable it is a skip."""
    pytester.makepyfile(test_x="""
        import pytest

        @pytest.mark.skipif(True, reason="no headless Chromium")
        def test_browser():
            pass

        def test_disk():
            pytest.skip("no mount rights")

        def test_ok():
            pass
    """)
    monkeypatch.delenv("HCNM_REQUIRE_ALL", raising=False)
    pytester.runpytest_subprocess("-p", "hcnm_lab.testing", "-p", "no:xdist").assert_outcomes(
        passed=1, skipped=2)
    monkeypatch.setenv("HCNM_REQUIRE_ALL", "1")
    res = pytester.runpytest_subprocess("-p", "hcnm_lab.testing", "-p", "no:xdist")
    res.assert_outcomes(passed=1, failed=1, errors=1)  # a skipif skips in setup: an error
    res.stdout.fnmatch_lines(["*HCNM_REQUIRE_ALL=1 allows no skip*no headless Chromium*",
                              "*HCNM_REQUIRE_ALL=1 allows no skip*no mount rights*"],
                             consecutive=False)
