"""Config blocks check themselves when built (hcnm_lab.schema): choices and own ranges."""

import dataclasses

import pytest

from hcnm_lab.config import TOP_KEYS, Settings
from hcnm_lab.errors import ConfigError
from hcnm_lab.plugins import load_plugins
from hcnm_lab.registry import LEARNERS, ROBOTS
from hcnm_lab.schema import LearnerCfg, OrientationCfg, RobotCfg, SimCfg, SubtasksCfg, choices

load_plugins()
BLOCKS = [SimCfg, SubtasksCfg, OrientationCfg,
          *(LEARNERS.get(n).params for n in LEARNERS.names()),
          *(ROBOTS.get(n).params for n in ROBOTS.names())]
CHOICES = [(block, name, options) for block in BLOCKS
           for name, options in choices(block).items()]


@pytest.mark.parametrize(("block", "name", "options"), CHOICES,
                         ids=[f"{b.__name__}.{n}" for b, n, _ in CHOICES])
def test_every_choice_takes_its_options_and_names_them_when_wrong(block, name, options):
    for option in options:
        assert getattr(block(**{name: option}), name) == option
    with pytest.raises(ConfigError) as err:
        block(**{name: "nope"})
    assert err.value.key == f"{block.key}.{name}"
    assert all(repr(o) in err.value.message for o in options)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("name", LEARNERS.names())
def test_every_learner_shares_the_declared_base(name):
    assert issubclass(LEARNERS.get(name).params, LearnerCfg)


@pytest.mark.parametrize("name", ROBOTS.names())
def test_every_robot_shares_the_declared_base(name):
    assert issubclass(ROBOTS.get(name).params, RobotCfg)


def test_top_level_keys_are_the_settings_fields():
    assert {f.name for f in dataclasses.fields(Settings)} == TOP_KEYS


@pytest.mark.parametrize(("block", "kw", "key"), [
    (SimCfg, {"dt": -0.1}, "sim.dt"),
    (SimCfg, {"dt": 0.5, "round_time_limit_s": 0.2}, "sim.round_time_limit_s"),
    (OrientationCfg, {"w_obs": -1.0}, "orientation.w_obs"),
    (SubtasksCfg, {"d_near_dynamic": 3.0}, "subtasks.d_near_dynamic"),
    (SubtasksCfg, {"side_deg": 20.0}, "subtasks.side_deg"),
])
def test_a_block_checks_its_own_ranges_when_built(block, kw, key):
    with pytest.raises(ConfigError) as err:
        block(**kw)
    assert err.value.key == key
