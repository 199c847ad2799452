"""A process's start-up without the cyclic garbage collector (hcnm_lab/core/startup.py): off
while a block loads, on again after it (also when it raises), frozen by an entry point
only, and on while the rounds play."""

from __future__ import annotations

import gc
import os
import subprocess
import sys

import pytest

from hcnm_lab.core.startup import loading


def test_the_collector_is_off_inside_and_on_after_even_when_the_block_raises():
    assert gc.isenabled()
    with loading():
        assert not gc.isenabled()
        with loading():  # inside another: changes nothing
            assert not gc.isenabled()
        assert not gc.isenabled()
    assert gc.isenabled()
    with pytest.raises(ValueError), loading():
        raise ValueError
    assert gc.isenabled()


def test_a_collector_turned_off_by_the_caller_stays_off():
    gc.disable()
    try:
        with loading():
            pass
        assert not gc.isenabled()
    finally:
        gc.enable()


def test_only_an_entry_point_freezes_what_it_loaded():
    """``freeze=True`` (an entry point's imports) moves what is alive out of the
    collector's reach; a block without it (library code, the caller's heap) does not."""
    code = """
import gc
from hcnm_lab.core.startup import loading
assert gc.get_freeze_count() == 0
with loading():
    import json
assert gc.get_freeze_count() == 0 and gc.isenabled()
with loading(freeze=True):
    import decimal
assert gc.get_freeze_count() > 0 and gc.isenabled()
print("ok")
"""
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 0 and p.stdout.strip() == "ok", p.stderr


def test_the_rounds_of_a_run_play_with_the_collector_on(cfg_for, monkeypatch):
    """Start-up runs without it, the rounds with it: a run of many rounds makes garbage
    in cycles that only the collector frees."""
    import hcnm_lab.runner as runner
    from hcnm_lab.app import run

    seen = []
    play = runner.run_rounds

    def run_rounds(*args, **kwargs):
        seen.append(gc.isenabled())
        return play(*args, **kwargs)

    monkeypatch.setattr(runner, "run_rounds", run_rounds)
    frozen = gc.get_freeze_count()
    run(cfg_for("env=static", "max_rounds=1", "eval_rounds=0", "sim.round_time_limit_s=5"))
    assert seen == [True] and gc.isenabled()
    # a library call leaves the heap as it was: it froze nothing (what is frozen can
    # still be freed, the pytest worker's collection froze: hcnm_lab.testing)
    assert gc.get_freeze_count() <= frozen


def test_the_suite_collected_without_the_collector_and_froze_what_that_loaded():
    """hcnm_lab.testing's ``pytest_collection``: this worker's collection (the imports of
    every test module) ran as an entry point's imports do, and the tests run with the
    collector on."""
    assert gc.isenabled()
    if os.environ.get("HCNM_STARTUP_GC") != "on":
        assert gc.get_freeze_count() > 10_000
