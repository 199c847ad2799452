# Held-out (never tuned on): two crossing movers. One disk moves along the diagonal
# x + y = 9 (crossing the straight start-goal line at (4.5, 4.5)) at 0.2 m/s, the other
# north-south along x = 5.5 (crossing it at (5.5, 5.5)) at 0.15 m/s; their paths cross
# each other at (5.5, 3.5). Two static obstacles, one near the start, one near the goal;
# every gap is >= 1.2 m edge to edge.
name: heldout_two_crossers
kind: literal
description: "held-out: two movers whose paths cross each other and the way to the goal"
arena: [10.0, 10.0]
start: {x: 1.5, y: 1.5, heading_deg: 45.0}
goal: {x: 8.5, y: 8.5}
goal_tolerance: 0.15
obstacles:
  - name: start_east
    shape: box
    center: [3.1, 1.35]
    size: [0.6, 1.7]
  - name: goal_south
    shape: circle
    center: [7.6, 7.0]
    radius: 0.5
dynamic_obstacles:
  - name: diagonal
    path: [[2.5, 6.5], [6.5, 2.5]]
    radius: 0.25
    speed: 0.2
    mode: ping_pong
  - name: vertical
    path: [[5.5, 2.0], [5.5, 8.5]]
    radius: 0.25
    speed: 0.15
    mode: ping_pong
params: {}
