# Held-out (never tuned on): mixed.yaml mirrored left-right (x -> 10 - x):
# start, goal, every obstacle and every mover path mirror; headings and box angles
# mirror too (heading -> 180 - heading, angle -> -angle).
name: heldout_mixed_mirror
kind: literal
description: "held-out: mixed mirrored left-right"
arena: [10, 10]
start: {x: 8.5, y: 1.5, heading_deg: 135}
goal: {x: 1.5, y: 8.5}
goal_tolerance: 0.15
obstacles:
  - name: middle
    shape: polygon
    vertices: [[5, 6], [4.4, 6.4], [3.7, 5.9], [3.7, 5.2], [4.4, 4.8], [5, 5.3]]
  - name: right
    shape: box
    center: [1.95, 4.7]
    size: [0.6, 1.8]
    angle_deg: -15
  - name: left
    shape: circle
    center: [5.2, 8]
    radius: 0.55
  - name: upper_right
    shape: polygon
    vertices: [[2.5, 7.6], [1.9, 7.1], [2.8, 6.9]]
dynamic_obstacles:
  - name: crosser
    path: [[9, 5.5], [4.5, 1]]
    radius: 0.25
    speed: 0.2
    mode: ping_pong
params: {}
