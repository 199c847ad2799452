"""Every scenario file in conf/env: it loads, builds, validates and is solvable."""

import math
from pathlib import Path

import pytest
from omegaconf import OmegaConf

from hcnm_lab.config.validate import validate_scene_config
from hcnm_lab.core.schema import EnvCfg
from hcnm_lab.engine.scenarios import build_scene
from hcnm_lab.planning import shortest_path_length

ENV_DIR = Path(__file__).resolve().parents[1] / "conf" / "env"
#: The benchmark scene is too large for the visibility graph and is covered separately.
BENCHMARK = {"scaled"}
SCENES = sorted(p.stem for p in ENV_DIR.glob("*.yaml") if p.stem not in BENCHMARK)
R, D_S, D_M, DT = 0.25, 0.1, 0.9, 0.1


def load_env(name: str) -> EnvCfg:
    return OmegaConf.to_object(
        OmegaConf.merge(OmegaConf.structured(EnvCfg), OmegaConf.load(ENV_DIR / f"{name}.yaml"))
    )


def test_the_paper_scenes_are_all_there():
    assert {"static", "dynamic", "mixed", "utrap"} <= set(SCENES)


@pytest.mark.parametrize("name", SCENES)
def test_scene_builds_validates_and_has_a_path(name):
    env = load_env(name)
    assert env.name == name
    validate_scene_config(env, R, D_S, D_M, DT)
    scene = build_scene(env)
    length = shortest_path_length(scene, R + D_S)
    assert math.isfinite(length)
    assert length >= scene.start_goal_distance - 1e-9


def test_dynamic_scene_is_the_static_scene_plus_movers():
    static, dynamic = load_env("static"), load_env("dynamic")
    assert dynamic.obstacles == static.obstacles
    for field in ("arena", "start", "goal", "goal_tolerance"):
        assert getattr(dynamic, field) == getattr(static, field)
    assert not static.dynamic_obstacles
    assert len(dynamic.dynamic_obstacles) == 1
    s, d = build_scene(static), build_scene(dynamic)
    assert all(a.equals(b) for a, b in zip(s.obstacles, d.obstacles, strict=True))


def test_static_scene_has_five_obstacles_of_mixed_shapes():
    env = load_env("static")
    assert len(env.obstacles) == 5
    assert {o.shape for o in env.obstacles} == {"polygon", "box", "circle"}


def test_benchmark_scene_builds_at_scale():
    env = load_env("scaled")
    assert env.kind == "random_field"
    scene = build_scene(env)
    assert len(scene.obstacles) == env.params["n_static"]
    assert len(scene.dynamic) == env.params["n_dynamic"]
    validate_scene_config(env, R, D_S, D_M, DT)


@pytest.mark.parametrize(("override", "says"), [
    ("env.params.n_static=[1,2]", "env.params.n_static: Value '[1, 2]' of type 'ListConfig' "
                                  "could not be converted to Integer"),
    ("env.params.n_static=abc", "env.params.n_static: Value 'abc' of type 'str' could not "
                                "be converted to Integer"),
    ("env.params.n_static=10000000", "env.params.n_static: must be a number in [0, 100000]; "
                                     "got 10000000"),
    ("env.params.n_dynamic=-1", "env.params.n_dynamic: must be a number in [0, 1000]; got -1"),
    ("env.params.size=nan", "env.params.size: must be a number in (0, 1000]; got nan"),
    ("+env.params.n_statc=3", "env.params.n_statc: unknown key; known keys: seed, n_static, "
                              "n_dynamic, size, keep_clear"),
])
def test_a_random_fields_params_are_checked_in_one_line(cfg_for, override, says):
    """A generated scene's counts and sizes are typed and bounded before anything is
    built (a scene someone hands the program cannot ask for ten million obstacles)."""
    from hcnm_lab.config.settings import settings_from
    from hcnm_lab.core.errors import ConfigError

    with pytest.raises(ConfigError) as err:
        settings_from(cfg_for("env=scaled", override))
    assert str(err.value) == says


def test_a_random_field_with_no_room_says_so_instead_of_looping(cfg_for):
    from hcnm_lab.config.build import build_world
    from hcnm_lab.config.settings import settings_from
    from hcnm_lab.core.errors import ConfigError

    s = settings_from(cfg_for("env=scaled", "env.params.keep_clear=100"))
    with pytest.raises(ConfigError, match=r"^env.params: placed 0 of n_static = 1000 "
                                          r"obstacles more than keep_clear = 100 m"):
        build_world(s)


def test_a_logged_mover_without_radius_or_body_is_the_former_default_disk():
    """A run logged when radius had a default (0.25 m) is rebuilt as it ran (the report,
    the animation); a scene given now needs one of the two (test_validate)."""
    from hcnm_lab.config.settings import typed

    logged = {"arena": [10, 10], "start": {"x": 1, "y": 1}, "goal": {"x": 9, "y": 9},
              "dynamic_obstacles": [{"path": [[3, 3], [5, 5]]}]}
    (m,) = build_scene(typed(EnvCfg, OmegaConf.create(logged), "env")).dynamic
    assert m.radius == 0.25 and m.body is None
