"""The fish plugin as an installed extension: registry, configs, CLI, and its absence."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from hcnm_lab.config.plugins import describe, load_plugins
from hcnm_lab.config.settings import settings_from
from hcnm_lab.core.registry import ROBOTS
from omegaconf import OmegaConf

HERE = Path(__file__).resolve().parent


def test_entry_point_registers_the_fish_with_its_source():
    load_plugins()
    entry = ROBOTS.get("fish")
    assert entry.source == "hcnm-lab-fish"
    assert entry.params.__name__ == "FishCfg"
    text = describe()
    assert "fish: robot: fish" in text
    assert "fish [hcnm-lab-fish]" in text


def test_configs_reach_hydra_through_the_search_path_plugin(compose_cfg):
    s = settings_from(compose_cfg("env=fishpond", "robot=fish", "subtasks=pond"))
    assert s.robot.name == "fish" and s.robot.body_length == 0.3
    assert s.env.arena == [3.0, 2.0]
    assert len(s.env.obstacles) == 4 and len(s.env.dynamic_obstacles) == 1
    # Start lower right, target upper left (Figs. 15-16).
    assert s.env.start.x > 1.5 > s.env.goal.x and s.env.start.y < 1.0 < s.env.goal.y


def test_experiment_preset_is_a_multirun_over_both_robots_and_20_seeds():
    from hcnm_lab.config.composition import CONF_DIR
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(CONF_DIR, version_base="1.3"):
        cfg = compose("config", overrides=["+experiment=fish"], return_hydra_config=True)
    assert str(cfg.hydra.mode) == "RunMode.MULTIRUN"
    assert dict(cfg.hydra.sweeper.params) == {"robot": "disk,fish", "seed": "range(20)"}
    assert cfg.env.name == "fishpond" and cfg.learner.name == "hcnm"
    assert cfg.experiment.name == "fish"
    # the paper's rule in the pond: a touch ends the round, for both robots
    assert cfg.sim.recovery == "end"
    # The particle is the fish without its body: same width, speed and turn rate.
    fish = OmegaConf.load(HERE.parent / "src/hcnm_lab_fish/conf/robot/fish.yaml")
    for key in ("radius", "speed", "turn_rate_deg_s", "d_s"):
        assert cfg.robot[key] == fish[key], key


@pytest.mark.slow
@pytest.mark.slow
def test_cli_runs_the_fish_in_the_pond(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "hcnm_lab", "env=fishpond", "robot=fish",
                           "max_rounds=1", "tracking=none"],
                          capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]


@pytest.mark.slow
def test_without_the_plugin_the_cli_lists_the_known_robots(run_without_plugin):
    proc = run_without_plugin("import runpy\n"
                              "runpy.run_module('hcnm_lab', run_name='__main__')",
                              "robot=fish", "max_rounds=1", "tracking=none")
    assert proc.returncode == 2
    assert proc.stderr.strip() == ("error: robot=fish: unknown option 'fish' of config "
                                   "group 'robot'; options: disk")


PROBE = r"""
import importlib.util, json
from hydra import compose, initialize_config_dir
from hcnm_lab.config.composition import CONF_DIR
from hcnm_lab.config.settings import settings_from
from hcnm_lab.core.errors import UserError
from hcnm_lab.config.plugins import load_plugins, describe
from hcnm_lab.core.registry import ROBOTS
out = {"importable": importlib.util.find_spec("hcnm_lab_fish") is not None}
out["plugins"] = load_plugins()
out["robots"] = ROBOTS.names()
out["describe"] = describe()
with initialize_config_dir(CONF_DIR, version_base="1.3"):
    for ov in ("env=fishpond", "+experiment=fish", "subtasks=pond"):
        try:
            compose("config", overrides=["tracking=none", ov])
            out[ov] = "composed"
        except Exception as e:
            out[ov] = str(e)
    cfg = compose("config", overrides=["tracking=none", "robot.name=fish"])
try:
    settings_from(cfg)
    out["robot.name=fish"] = "valid"
except UserError as e:
    out["robot.name=fish"] = str(e)
print(json.dumps(out))
"""


@pytest.mark.slow
def test_without_the_plugin_its_names_are_absent(run_without_plugin):
    proc = run_without_plugin(PROBE)
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["importable"] is False
    assert "fish" not in out["plugins"]
    assert out["robots"] == ["disk"]
    assert "fish" not in out["describe"].split("Registered names:")[1]
    assert "Could not find 'env/fishpond'" in out["env=fishpond"]
    assert "Available options in 'env'" in out["env=fishpond"]
    assert "static" in out["env=fishpond"]
    assert "Could not find 'experiment/fish'" in out["+experiment=fish"]
    assert "Could not find 'subtasks/pond'" in out["subtasks=pond"]
    assert out["robot.name=fish"] == "robot.name: unknown robot 'fish'; known: disk"
