# Held-out (never tuned on): mixed.yaml with start and goal swapped: the robot
# starts at the upper right and heads to the lower left; obstacles and movers unchanged.
name: heldout_mixed_swap
kind: literal
description: "held-out: mixed with start and goal swapped"
arena: [10, 10]
start: {x: 8.5, y: 8.5, heading_deg: 225}
goal: {x: 1.5, y: 1.5}
goal_tolerance: 0.15
obstacles:
  - name: middle
    shape: polygon
    vertices: [[5, 5.3], [5.6, 4.8], [6.3, 5.2], [6.3, 5.9], [5.6, 6.4], [5, 6]]
  - name: right
    shape: box
    center: [8.05, 4.7]
    size: [0.6, 1.8]
    angle_deg: 15
  - name: left
    shape: circle
    center: [4.8, 8]
    radius: 0.55
  - name: upper_right
    shape: polygon
    vertices: [[7.2, 6.9], [8.1, 7.1], [7.5, 7.6]]
dynamic_obstacles:
  - name: crosser
    path: [[1, 5.5], [5.5, 1]]
    radius: 0.25
    speed: 0.2
    mode: ping_pong
params: {}
