"""Golden runs: a fixed config and seed give the same run, bit for bit, across refactors.

Each case plays a short run (3 learning rounds, 1 evaluation round) with tracking off
and compares every round's records (wall time aside), a SHA-256 of its trajectory array
and of its decision list with the copy stored in ``tests/golden/runs.json``. The stored
copy changes only with a deliberate change of behaviour, in a commit that says so:

    python tests/test_golden.py --update
"""

from __future__ import annotations

import hashlib
import json
import math
import sys
from pathlib import Path

import pytest

from hcnm_lab.assemble import assemble
from hcnm_lab.runner import play_round

STORE = Path(__file__).parent / "golden" / "runs.json"

#: name -> overrides. Every paper scene, every learner, both recoveries, a held-out scene
#: with walls and timed movers, and the fish with its own pond.
CASES: dict[str, list[str]] = {
    "static-hcnm": ["env=static", "learner=hcnm", "seed=1"],
    "dynamic-hcnm-restore": ["env=dynamic", "learner=hcnm", "seed=2", "sim.recovery=restore"],
    "mixed-hcnm": ["env=mixed", "learner=hcnm", "seed=3"],
    # SPEC 4's error weights, as the single CNM ran before its own (its default since
    # 2026-12-17): the run stored before the orientation became a config group
    "mixed-cnm": ["env=mixed", "learner=cnm", "seed=4", "~orientation/tuned@orientation"],
    "mixed-cnm-own-weights": ["env=mixed", "learner=cnm", "seed=4"],
    "utrap-hrlm": ["env=utrap", "learner=hrlm", "seed=5"],
    "timed_door-hcnm": ["env=heldout_timed_door", "learner=hcnm", "seed=6"],
    "scaled-hrlm": ["env=scaled", "learner=hrlm", "seed=7"],
    "fishpond-fish": ["env=fishpond", "robot=fish", "subtasks=pond", "learner=hcnm",
                      "seed=8"],
}
LEARN_ROUNDS, EVAL_ROUNDS = 3, 1


def _digest(a) -> str:
    return hashlib.sha256(a).hexdigest()[:16]


def play(overrides: list[str]) -> list[dict]:
    """The case's rounds as plain data: records, trajectory and decision digests."""
    _, w = assemble(overrides)
    out = []
    for i in range(LEARN_ROUNDS + EVAL_ROUNDS):
        res = play_round(w, greedy=i >= LEARN_ROUNDS)
        rec = {k: (None if isinstance(v, float) and math.isnan(v) else v)
               for k, v in sorted(res.records.items()) if k != "round/wall_time_s"}
        out.append({
            "records": rec,
            "trajectory": _digest(res.trajectory.astype(float).tobytes()),
            "decisions": _digest(repr(res.decisions).encode()),
        })
    return out


def _stored() -> dict:
    return json.loads(STORE.read_text()) if STORE.exists() else {}


@pytest.mark.parametrize("name", sorted(CASES))
def test_golden_run(name):
    stored = _stored()
    assert name in stored, f"no stored copy of {name}: run python tests/test_golden.py --update"
    got = play(CASES[name])
    for i, (g, want) in enumerate(zip(got, stored[name], strict=True), 1):
        assert g["records"] == want["records"], f"{name} round {i}: records differ"
        assert g["trajectory"] == want["trajectory"], f"{name} round {i}: trajectory differs"
        assert g["decisions"] == want["decisions"], f"{name} round {i}: decisions differ"


if __name__ == "__main__":
    if "--update" not in sys.argv:
        sys.exit("usage: python tests/test_golden.py --update")
    STORE.parent.mkdir(exist_ok=True)
    STORE.write_text(json.dumps({n: play(o) for n, o in sorted(CASES.items())}, indent=1)
                     + "\n")
    print(f"wrote {STORE}")
