"""Config blocks check themselves when built (hcnm_lab.schema): choices and own ranges."""

import dataclasses
import math
from pathlib import Path

import pytest
from annotated_types import Ge, Gt, Le, Lt
from omegaconf import OmegaConf

from hcnm_lab.config.composition import CONF_DIR
from hcnm_lab.config.settings import TOP_KEYS, Settings
from hcnm_lab.errors import ConfigError
from hcnm_lab.plugins import load_plugins
from hcnm_lab.registry import LEARNERS, ROBOTS
from hcnm_lab.schema import (
    LearnerCfg,
    OrientationCfg,
    RandomFieldCfg,
    RobotCfg,
    SimCfg,
    SubtasksCfg,
    bounds,
    choices,
)

load_plugins()
#: The values a block has no default for: sim's are written once, in conf/config.yaml.
BASE = {SimCfg: dict(OmegaConf.load(Path(CONF_DIR) / "config.yaml").sim)}


def make(block, **kw):
    """``block`` built from ``kw`` over :data:`BASE`."""
    return block(**{**BASE.get(block, {}), **kw})


BLOCKS = [SimCfg, SubtasksCfg, OrientationCfg, RandomFieldCfg,
          *(LEARNERS.get(n).params for n in LEARNERS.names()),
          *(ROBOTS.get(n).params for n in ROBOTS.names())]
CHOICES = [(block, name, options) for block in BLOCKS
           for name, options in choices(block).items()]
BOUNDS = [(block, name, rules) for block in BLOCKS for name, rules in bounds(block).items()]


@pytest.mark.parametrize(("block", "name", "options"), CHOICES,
                         ids=[f"{b.__name__}.{n}" for b, n, _ in CHOICES])
def test_every_choice_takes_its_options_and_names_them_when_wrong(block, name, options):
    for option in options:
        assert getattr(make(block, **{name: option}), name) == option
    with pytest.raises(ConfigError) as err:
        make(block, **{name: "nope"})
    assert err.value.key == f"{block.key}.{name}"
    assert all(repr(o) in err.value.message for o in options)
    assert "\n" not in str(err.value)


def _outside(rule) -> float | None:
    """A value just past ``rule``'s bound (None for a predicate)."""
    for kind, attr, step in ((Gt, "gt", 0.0), (Ge, "ge", -0.5), (Lt, "lt", 0.0), (Le, "le", 0.5)):
        if isinstance(rule, kind):
            return getattr(rule, attr) + step
    return None


def test_the_bounds_are_declared_on_every_block_that_has_numbers():
    assert {b for b, _, _ in BOUNDS} >= {SimCfg, SubtasksCfg, OrientationCfg,
                                         LEARNERS.get("hcnm").params, LEARNERS.get("hrlm").params}


@pytest.mark.parametrize(("block", "name", "rules"), BOUNDS,
                         ids=[f"{b.__name__}.{n}" for b, n, _ in BOUNDS])
def test_every_bounded_number_rejects_what_lies_past_its_bounds_in_one_line(block, name, rules):
    make(block)  # the defaults lie inside
    for bad in [_outside(r) for r in rules] + [math.inf, math.nan]:
        if bad is None:
            continue
        with pytest.raises(ConfigError) as err:
            make(block, **{name: bad})
        assert err.value.key == f"{block.key}.{name}", bad
        assert err.value.message.startswith("must be a") and "\n" not in str(err.value)
        assert err.value.message.endswith(f"got {bad!r}")


@pytest.mark.parametrize(("block", "kw", "says"), [
    (SimCfg, {"dt": 0.0}, "sim.dt: must be a positive number; got 0.0"),
    (OrientationCfg, {"w_obs": -1.0}, "orientation.w_obs: must be a number >= 0; got -1.0"),
    (SubtasksCfg, {"theta_ds_deg": 181.0},
     "subtasks.theta_ds_deg: must be a number in [0, 180]; got 181.0"),
    (SubtasksCfg, {"theta_zero_deg": 180.0},
     "subtasks.theta_zero_deg: must be a number in [0, 180); got 180.0"),
    (LEARNERS.get("hcnm").params, {"cooling": 0.0},
     "learner.cooling: must be a number in (0, 1]; got 0.0"),
    (LEARNERS.get("hcnm").params, {"p_max": 1.0}, "learner.p_max: must be a number < 1; got 1.0"),
    (ROBOTS.get("fish").params, {"c1": math.inf}, "robot.c1: must be a finite number; got inf"),
])
def test_the_bound_says_what_the_value_must_be(block, kw, says):
    with pytest.raises(ConfigError) as err:
        make(block, **kw)
    assert str(err.value) == says


def test_an_optional_bounded_number_may_be_left_out():
    assert SubtasksCfg(d_near_static=None).d_near_static is None
    with pytest.raises(ConfigError, match="subtasks.d_near_static: must be a positive number"):
        SubtasksCfg(d_near_static=0.0)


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
        make(block, **kw)
    assert err.value.key == key


def test_sims_defaults_are_written_once_in_the_apps_config():
    """The schema has no default of its own for sim's keys (conf/config.yaml's are the
    ones): a config without one says it is missing, naming it."""
    assert all(f.default is dataclasses.MISSING for f in dataclasses.fields(SimCfg))
    from hcnm_lab.config.settings import typed

    with pytest.raises(ConfigError) as err:
        typed(SimCfg, {"dt": 0.1, "recovery": "wait_clear", "engine": "events"}, "sim")
    assert str(err.value) == "sim.round_time_limit_s: missing; this key is required"
