"""Scenes by path, scene names, required keys and the scene's own limits
(hcnm_lab.config.scene_file, the env block of hcnm_lab.config.settings.settings_from)."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from hcnm_lab.config.settings import settings_from
from hcnm_lab.core.errors import ConfigError

SCENE = """\
arena: [10.0, 6.0]
start: {x: 1.0, y: 1.0, heading_deg: 30.0}
goal: {x: 9.0, y: 5.0}
round_time_limit_s: 120.0
obstacles:
  - {name: bend, shape: wall, points: [[3.0, 0.0], [3.0, 3.5], [6.0, 3.5]], thickness: 0.3}
dynamic_obstacles:
  - {name: late, path: [[7.5, 0.6], [7.5, 5.4]], radius: 0.25, delay_s: 10.0, pauses: [2.0, 0.0]}
"""


@pytest.fixture
def scene_file(tmp_path):
    path = tmp_path / "corridor.yaml"  # a flat folder, no env/ inside
    path.write_text(SCENE)
    return path


def error_of(cfg_for, *overrides) -> ConfigError:
    with pytest.raises(ConfigError) as info:
        settings_from(cfg_for(*overrides))
    assert "\n" not in str(info.value)
    return info.value


def test_a_scene_file_by_path(cfg_for, scene_file):
    for override in (f"env={scene_file}", f"env.file={scene_file}", f"+env.file={scene_file}"):
        s = settings_from(cfg_for(override))
        assert s.env.name == "corridor"  # defaults to the file name
        assert s.env.source == str(scene_file.resolve()) and s.env.file is None
        assert s.env.obstacles[0].shape == "wall" and s.env.dynamic_obstacles[0].delay_s == 10.0
        assert s.sim.round_time_limit_s == 120.0  # the scene's own limit


def test_env_overrides_apply_on_top_of_the_file(cfg_for, scene_file):
    s = settings_from(cfg_for(f"env={scene_file}", "env.goal_tolerance=0.3",
                              "env.round_time_limit_s=50"))
    assert s.env.goal_tolerance == 0.3 and s.sim.round_time_limit_s == 50.0


def test_a_command_line_sim_limit_beats_the_scenes(cfg_for, scene_file):
    s = settings_from(cfg_for(f"env={scene_file}", "sim.round_time_limit_s=30"))
    assert s.sim.round_time_limit_s == 30.0


def test_the_round_limit_is_decided_by_one_rule():
    """The command line's sim limit beats the scene's own, which beats sim's."""
    from hcnm_lab.config.scene_file import round_time_limit

    assert round_time_limit(300.0, None) == 300.0
    assert round_time_limit(300.0, 120.0) == 120.0
    assert round_time_limit(30.0, 120.0, ["env=x", "sim.round_time_limit_s=30"]) == 30.0
    assert round_time_limit(30.0, 120.0, ["++sim.round_time_limit_s=30"]) == 30.0
    assert round_time_limit(30.0, 120.0, ["env.round_time_limit_s=120"]) == 120.0


@pytest.mark.parametrize(("overrides", "limit"), [((), 120.0),
                                                  (("sim.round_time_limit_s=30",), 30.0)])
def test_the_config_a_run_logs_says_the_limit_it_plays(cfg_for, scene_file, overrides, limit):
    """The resolved config (what MLflow's params are made of) holds the limit the
    settings play under sim.round_time_limit_s, the key the report reads."""
    cfg = cfg_for(f"env={scene_file}", *overrides)
    assert settings_from(cfg).sim.round_time_limit_s == limit
    assert cfg.sim.round_time_limit_s == limit
    assert settings_from(cfg).sim.round_time_limit_s == limit  # and again: it is resolved


def test_the_same_config_gives_the_same_settings_inside_a_hydra_job(cfg_for, scene_file):
    """settings_from reads its arguments only: inside a Hydra job whose command line
    set sim.round_time_limit_s, a config composed without it keeps its scene's limit
    (before, the job's overrides were read from Hydra's state and dropped it)."""
    from hydra import compose, initialize_config_dir
    from hydra.core.hydra_config import HydraConfig

    from hcnm_lab.config.composition import CONF_DIR

    outside = settings_from(cfg_for(f"env={scene_file}"))
    with initialize_config_dir(CONF_DIR, version_base="1.3"):
        job = compose("config", overrides=["sim.round_time_limit_s=30"],
                      return_hydra_config=True)
    assert list(job.hydra.overrides.task) == ["sim.round_time_limit_s=30"]
    HydraConfig.instance().set_config(job)
    try:
        inside = settings_from(cfg_for(f"env={scene_file}"))
    finally:
        HydraConfig.instance().cfg = None
    assert inside.sim.round_time_limit_s == outside.sim.round_time_limit_s == 120.0
    assert inside == outside


def test_the_scene_limit_is_validated(cfg_for):
    err = error_of(cfg_for, "env=static", "+env.round_time_limit_s=-5")
    assert str(err) == "env.round_time_limit_s: must be a positive number; got -5.0"


def test_a_yaml_syntax_error_names_file_line_and_column(cfg_for, tmp_path):
    bad = tmp_path / "broken.yaml"
    bad.write_text("arena: [10, 6]\nstart: {x: 1, y: 1\ngoal: {x: 9, y: 5}\n")
    with pytest.raises(ConfigError) as info:
        cfg_for(f"env={bad}")
    assert str(info.value).startswith(f"env.file: {bad}:3:5: YAML syntax error: ")
    assert "\n" not in str(info.value)


def test_a_missing_file(cfg_for, tmp_path):
    with pytest.raises(ConfigError, match="^env.file: .*nope.yaml: no such scene file"):
        cfg_for(f"env={tmp_path / 'nope.yaml'}")


def test_a_name_that_is_not_the_file_name_is_an_error(cfg_for, tmp_path):
    other = tmp_path / "named.yaml"
    other.write_text("name: other\n" + SCENE)
    with pytest.raises(ConfigError) as info:
        cfg_for(f"env={other}")
    assert str(info.value) == ("env.name: 'other' is not the name of the scene file named.yaml; "
                               "a scene is named by its file: write name: named or leave name out")
    with pytest.raises(ConfigError, match="^env.name: 'foo' is not the name of env=static"):
        cfg_for("env=static", "env.name=foo")


def test_a_group_scene_without_a_name_gets_its_file_name(cfg_for):
    assert settings_from(cfg_for("env=utrap", "~env.name")).env.name == "utrap"


@pytest.mark.parametrize("key", ["goal", "start", "arena"])
def test_required_scene_keys(cfg_for, key):
    err = error_of(cfg_for, "env=static", f"~env.{key}")
    assert str(err) == f"env.{key}: missing; this key is required"


def test_a_required_coordinate(cfg_for):
    err = error_of(cfg_for, "env=static", "~env.start.y")
    assert str(err) == "env.start.y: missing; this key is required"


@pytest.mark.slow
def test_a_wrong_nested_key_names_its_own_path(cfg_for):
    err = error_of(cfg_for, "env=static", "+env.obstacles.2.thickness=abc")
    assert err.key == "env.obstacles[2].thickness"
    err = error_of(cfg_for, "env=static", "+env.obstacles.0.bogus=1")
    assert err.key == "env.obstacles[0].bogus" and "known keys: shape, vertices" in err.message
    err = error_of(cfg_for, "env=dynamic", "env.dynamic_obstacles.0.speed=[1]")
    assert err.key == "env.dynamic_obstacles[0].speed"
    # inside a mover's optional body block: its own keys
    err = error_of(cfg_for, "env=dynamic", "env.dynamic_obstacles.0.radius=null",
                   "+env.dynamic_obstacles.0.body={shape: box, sizes: [1, 1]}")
    assert str(err) == ("env.dynamic_obstacles[0].body.sizes: unknown key; known keys: shape, "
                        "vertices, center, size, angle_deg, rotate")


def test_bench_takes_a_scene_path(scene_file):
    """The benchmark checks a scene given by path like one given by name: a good file
    passes, the same file with a bad value is one line naming the file's key."""
    from hcnm_lab.bench import check_configs

    assert check_configs([str(scene_file), "static"], ["hcnm"], []) is None
    bad = scene_file.with_name("bad.yaml")
    bad.write_text(scene_file.read_text().replace("name: corridor", "name: bad")
                   .replace("arena: [10.0, 6.0]", "arena: [10.0, -6.0]"))
    with pytest.raises(SystemExit) as e:
        check_configs([str(bad)], ["hcnm"], [])
    assert str(e.value).startswith(f"bench: env={bad} learner=hcnm: env.arena"), str(e.value)


@pytest.mark.slow
def test_the_cli_runs_a_scene_by_path_and_reports_a_bad_one_in_one_line(scene_file, tmp_path):
    env = {**os.environ, "HYDRA_FULL_ERROR": "0"}

    def cli(*args):
        return subprocess.run([sys.executable, "-m", "hcnm_lab", *args, "tracking=none",
                               "max_rounds=1", "eval_rounds=0", "env.round_time_limit_s=2"],
                              cwd=tmp_path, env=env, capture_output=True, text=True)

    ok = cli(f"env={scene_file.name}")
    assert ok.returncode == 0, ok.stderr
    (Path(tmp_path) / "nameless.yaml").write_text(SCENE.replace("arena: [10.0, 6.0]\n", ""))
    bad = cli("env=nameless.yaml")
    assert bad.returncode == 2
    assert bad.stderr.strip() == "error: env.arena: missing; this key is required"


def test_the_documented_scene_runs_by_path_without_warnings(cfg_for, tmp_path, capsys):
    readme = (Path(__file__).resolve().parents[1] / "docs" / "scenarios.md").read_text()
    start = readme.index("# conf/env/corridor.yaml")
    path = tmp_path / "corridor.yaml"
    path.write_text(readme[start:readme.index("```", start)])
    s = settings_from(cfg_for(f"env={path}"))
    assert s.env.name == "corridor" and s.sim.round_time_limit_s == 400.0
    assert {o.shape for o in s.env.obstacles} == {"wall", "box", "circle", "polygon"}
    assert "warning" not in capsys.readouterr().err
