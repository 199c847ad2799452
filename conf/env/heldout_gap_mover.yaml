# Held-out (never tuned on): a gap with a mover behind it. A wall across the arena at
# y = 5 leaves one 1.6 m gap (x 4.2..5.8); just north of it a disk the size of the robot
# patrols east-west at 0.2 m/s across the gap's exit, so the robot must time its way
# through. The mover keeps 0.75 m from the wall.
name: heldout_gap_mover
kind: literal
description: "held-out: one gap in a wall across the arena, a mover patrolling behind it"
arena: [10.0, 10.0]
start: {x: 1.5, y: 1.5, heading_deg: 45.0}
goal: {x: 8.5, y: 8.5}
goal_tolerance: 0.15
obstacles:
  - name: wall_west
    shape: box
    center: [2.1, 5.0]
    size: [4.2, 0.4]
  - name: wall_east
    shape: box
    center: [7.9, 5.0]
    size: [4.2, 0.4]
  - name: start_rock
    shape: circle
    center: [3.2, 2.8]
    radius: 0.5
dynamic_obstacles:
  - name: patroller
    path: [[3.0, 6.2], [7.0, 6.2]]
    radius: 0.25
    speed: 0.2
    mode: ping_pong
params: {}
