"""Config blocks check themselves when built (hcnm_lab.core.schema): choices and own ranges."""

import dataclasses
import math

import pytest
from annotated_types import Ge, Gt, Le, Lt

from hcnm_lab.config.plugins import load_plugins
from hcnm_lab.config.settings import TOP_KEYS, Settings
from hcnm_lab.core.errors import ConfigError
from hcnm_lab.core.registry import LEARNERS, ROBOTS
from hcnm_lab.core.schema import (
    LearnerCfg,
    OrientationCfg,
    RandomFieldCfg,
    RobotCfg,
    SimCfg,
    SubtasksCfg,
    TrackingCfg,
    bounds,
    choices,
)
from hcnm_lab.testing import conf_values

load_plugins()


#: The blocks whose values are written once, in conf/ (the schema has none of its own),
#: each with the overrides that give its file, and the fields it leaves to
#: :class:`LearnerCfg` (the keys every learner shares, defaulted there for plugins).
WRITTEN_IN_CONF = {
    SimCfg: ("sim", ()),
    SubtasksCfg: ("subtasks", ("subtasks=signed", "~subtasks/tuned@subtasks")),
    OrientationCfg: ("orientation", ("~orientation/tuned@orientation",)),
    TrackingCfg: ("tracking", ("tracking=mlflow",)),
    # every registered robot and learner, the plugins' too (a learner's tuned values merged)
    **{ROBOTS.get(n).params: ("robot", (f"robot={n}",)) for n in ROBOTS.names()},
    **{LEARNERS.get(n).params: ("learner", (f"learner={n}",)) for n in LEARNERS.names()},
}
SHARED = {f.name for f in dataclasses.fields(LearnerCfg)}
#: The values a block has no default for, from conf/.
BASE = {block: conf_values(key, *overrides) for block, (key, overrides) in WRITTEN_IN_CONF.items()}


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
    assert make(SubtasksCfg, d_near_static=None).d_near_static is None
    with pytest.raises(ConfigError, match="subtasks.d_near_static: must be a positive number"):
        make(SubtasksCfg, d_near_static=0.0)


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


@pytest.mark.parametrize("block", list(WRITTEN_IN_CONF), ids=lambda b: b.__name__)
def test_each_default_is_written_once_in_conf_and_a_key_left_out_is_named(block):
    """The schema has no value of its own for these blocks' keys (their conf/ files have
    them): each conf/ file gives every key, and a config without one says it is missing,
    naming it."""
    from hcnm_lab.config.settings import typed

    key, _ = WRITTEN_IN_CONF[block]
    own = [f for f in dataclasses.fields(block)
           if not (issubclass(block, LearnerCfg) and f.name in SHARED)]
    assert own and all(f.default is dataclasses.MISSING
                       and f.default_factory is dataclasses.MISSING for f in own)
    typed(block, BASE[block], key)  # the file gives every key
    for f in own:
        with pytest.raises(ConfigError) as err:
            typed(block, {k: v for k, v in BASE[block].items() if k != f.name}, key)
        assert str(err.value) == f"{key}.{f.name}: missing; this key is required"
