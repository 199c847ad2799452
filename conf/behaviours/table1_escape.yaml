# An experiment, not the paper's and not a default: Table I (table1.yaml) with one more
# static leaf under A11 and A12, a 60-degree turn in place (no advance), a way out of the
# pocket where every Table I static leaf (at most 22 degrees, then 50-200 mm ahead)
# collides (issue 12, docs/plugins.md). Every learner sees the same set.
# Measured (HCNM, tuning seeds 100000-100019, converged share, Table I -> this):
#   fishpond particle 20% -> 35%, fish 5% -> 10%; static 100% -> 95%, dynamic 95% -> 80%,
#   mixed 95% -> 100%, utrap 95% -> 5% (it turns in place inside the trap until time runs
#   out). It does not help: kept so that the measurement can be re-run,
#   behaviours=table1_escape.
name: table1_escape
stand_still_s: 0.5
subtasks:
  static:
  - name: a1
    turn_deg: -20
    advance_mm: 100
    children:
    - {name: a111, turn_deg: -22, advance_mm: 50}
    - {name: a112, turn_deg: -15, advance_mm: 100}
    - {name: a113, turn_deg: -10, advance_mm: 100}
    - {name: a114, turn_deg: -60, advance_mm: 0}
  - name: a2
    turn_deg: 20
    advance_mm: 100
    children:
    - {name: a121, turn_deg: 22, advance_mm: 50}
    - {name: a122, turn_deg: 15, advance_mm: 100}
    - {name: a123, turn_deg: 10, advance_mm: 100}
    - {name: a124, turn_deg: 60, advance_mm: 0}
  - {name: a3, turn_deg: 0, advance_mm: 200}
  dynamic:
  - name: a1
    turn_deg: -20
    advance_mm: 100
    children:
    - {name: a211, turn_deg: -25, advance_mm: 50}
    - {name: a212, turn_deg: -15, advance_mm: 50}
    - {name: a213, turn_deg: -10, advance_mm: 50}
  - name: a2
    turn_deg: 20
    advance_mm: 100
    children:
    - {name: a221, turn_deg: 25, advance_mm: 50}
    - {name: a222, turn_deg: 15, advance_mm: 50}
    - {name: a223, turn_deg: 10, advance_mm: 50}
  - name: a3
    turn_deg: 0
    advance_mm: 200
    children:
    - {name: a231, stand_still: true}
    - {name: a232, turn_deg: -5, advance_mm: 50}
    - {name: a233, turn_deg: 5, advance_mm: 50}
  target:
  - name: a1
    turn_deg: -20
    advance_mm: 100
    children:
    - {name: a311, turn_deg: -10, advance_mm: 100}
    - {name: a312, turn_deg: -5, advance_mm: 100}
    - {name: a313, turn_deg: 0, advance_mm: 100}
  - name: a2
    turn_deg: 20
    advance_mm: 100
    children:
    - {name: a321, turn_deg: 10, advance_mm: 100}
    - {name: a322, turn_deg: 5, advance_mm: 100}
    - {name: a323, turn_deg: 0, advance_mm: 100}
  - {name: a3, turn_deg: 0, advance_mm: 200}
