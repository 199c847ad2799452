# Held-out (never tuned on): a wall with a door and a timed guard. A wall across the arena
# at y = 6 (two polylines 0.3 m thick) leaves a 1.4 m door at x 4.3..5.7 and a 1.35 m
# way round at its east end. A guard stands just north of the door for the first 5 s,
# then patrols east-west at 0.25 m/s, waiting 3 s at each end; a second mover crosses the
# lower half north-south at 0.3 m/s, starting half-way round its cycle (at its north end).
name: heldout_timed_door
kind: literal
description: "held-out: a door in a wall, a guard that waits then patrols, a phased crosser"
arena: [10.0, 10.0]
start: {x: 1.5, y: 1.5, heading_deg: 45.0}
goal: {x: 8.5, y: 8.5}
goal_tolerance: 0.15
obstacles:
  - name: wall_west
    shape: wall
    points: [[0.0, 6.0], [4.3, 6.0]]
    thickness: 0.3
  - name: wall_east
    shape: wall
    points: [[5.7, 6.0], [8.5, 6.0]]
    thickness: 0.3
  - name: start_rock
    shape: circle
    center: [3.3, 3.0]
    radius: 0.5
dynamic_obstacles:
  - name: guard
    path: [[3.5, 6.9], [6.5, 6.9]]
    radius: 0.25
    speed: 0.25
    mode: ping_pong
    pauses: [3.0, 3.0]
    delay_s: 5.0
    start_point: [5.0, 6.9]
  - name: crosser
    path: [[6.5, 1.0], [6.5, 4.5]]
    radius: 0.25
    speed: 0.3
    mode: ping_pong
    phase: 0.5
params: {}
