"""Golden runs: a fixed config and seed give the same run across refactors and CPUs.

Each case plays a short run (3 learning rounds, 1 evaluation round) with tracking off
and compares it with the copy stored in ``tests/golden/runs.json``:

- **exactly**: a SHA-256 of every round's trajectory array (ticks, poses, decision
  indices, collision flags) and of its decision list, and every record whose stored
  value is a whole number (successes, collisions, decisions, states visited, ...);
- **to a relative tolerance** of :data:`REL_TOL`: the other records, floats derived by
  reductions (a mean of entropies, a share, a path length). NumPy's ``log``, ``exp``
  and sums take other code paths on other CPUs (AVX-512 against AVX2), which moves
  such a float by an ulp or two while the run itself, every pose and decision, is the
  same; a last-digit comparison of them failed on a new machine (issue 31).

The stored copy changes only with a deliberate change of behaviour, in a commit that
says so (one case, or all with ``--all``):

    python tests/test_golden.py --update mixed-hcnm
    python tests/test_golden.py --update --all
"""

from __future__ import annotations

import hashlib
import json
import math
import sys
from pathlib import Path

import pytest

from hcnm_lab.config.assemble import assemble
from hcnm_lab.runner import play_round

STORE = Path(__file__).parent / "golden" / "runs.json"

#: name -> overrides. Every paper scene, every learner, both recoveries, a held-out scene
#: with walls and timed movers, and the fish with its own pond.
CASES: dict[str, list[str]] = {
    "static-hcnm": ["env=static", "learner=hcnm", "seed=1"],
    "dynamic-hcnm-restore": ["env=dynamic", "learner=hcnm", "seed=2", "sim.recovery=restore"],
    "mixed-hcnm": ["env=mixed", "learner=hcnm", "seed=3"],
    # docs/model.md §4's error weights, as the single CNM ran before its own (its default since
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
#: How far a derived float may move: a few ulps, far below any change of behaviour.
REL_TOL = 1e-12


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


def _exact(v) -> bool:
    """A stored value compared exactly: text, None (NaN) and whole numbers."""
    return not isinstance(v, float) or v.is_integer()


def differences(got: list[dict], want: list[dict]) -> list[str]:
    """What differs between two plays of a case, one line each (empty: the same run)."""
    out = []
    if len(got) != len(want):
        return [f"{len(got)} rounds against {len(want)} stored"]
    for i, (g, w) in enumerate(zip(got, want, strict=True), 1):
        for what in ("trajectory", "decisions"):
            if g[what] != w[what]:
                out.append(f"round {i}: {what} differs")
        gr, wr = g["records"], w["records"]
        for k in sorted(set(gr) | set(wr)):
            a, b = gr.get(k, "missing"), wr.get(k, "missing")
            same = a == b if _exact(b) or _exact(a) else math.isclose(a, b, rel_tol=REL_TOL)
            if not same:
                out.append(f"round {i}: {k} {a!r} != stored {b!r}")
    return out


@pytest.mark.parametrize("name", sorted(CASES))
def test_golden_run(name):
    stored = _stored()
    assert name in stored, f"no stored copy of {name}: run python tests/test_golden.py --update"
    diff = differences(play(CASES[name]), stored[name])
    assert not diff, f"{name}: " + "; ".join(diff[:5])


def test_the_comparison_is_exact_on_counts_and_tolerant_on_derived_floats():
    """An ulp on a derived float passes; a count, a trajectory or a float beyond the
    tolerance fails."""
    want = _stored()["mixed-hcnm"]
    same = json.loads(json.dumps(want))
    assert differences(same, want) == []
    ent = want[0]["records"]["learner/mean_entropy"]
    same[0]["records"]["learner/mean_entropy"] = math.nextafter(ent, 2.0)
    assert differences(same, want) == []
    for key, value in (("learner/mean_entropy", ent * (1 + 1e-9)),
                       ("round/collisions", want[0]["records"]["round/collisions"] + 1),
                       ("round/sim_time_s", want[0]["records"]["round/sim_time_s"] + 0.1)):
        bad = json.loads(json.dumps(want))
        bad[0]["records"][key] = value
        assert differences(bad, want) == [f"round 1: {key} {value!r} != stored "
                                          f"{want[0]['records'][key]!r}"]
    bad = json.loads(json.dumps(want))
    bad[2]["trajectory"] = "0" * 16
    assert differences(bad, want) == ["round 3: trajectory differs"]


@pytest.mark.slow
def test_a_changed_behaviour_fails_the_goldens():
    """A deliberate change of behaviour (HCNM's value memory smoothed a little less)
    changes the run: the goldens catch it, in its trajectory and decisions."""
    diff = differences(play([*CASES["static-hcnm"], "learner.beta=0.45"]),
                       _stored()["static-hcnm"])
    assert any("trajectory differs" in d for d in diff), diff
    assert any("decisions differs" in d for d in diff), diff


if __name__ == "__main__":
    args = sys.argv[1:]
    names = sorted(CASES) if "--all" in args else [a for a in args if a in CASES]
    if "--update" not in args or not names or set(args) - {"--update", "--all", *names}:
        sys.exit("usage: python tests/test_golden.py --update (--all | CASE ...); cases: "
                 + ", ".join(sorted(CASES)))
    STORE.parent.mkdir(exist_ok=True)
    stored = _stored()
    stored.update({n: play(CASES[n]) for n in names})
    STORE.write_text(json.dumps(dict(sorted(stored.items())), indent=1) + "\n")
    print(f"wrote {', '.join(names)} to {STORE}")
