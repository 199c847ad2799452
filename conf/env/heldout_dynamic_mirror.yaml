# Held-out (never tuned on): dynamic.yaml mirrored left-right (x -> 10 - x):
# start, goal, every obstacle and every mover path mirror; headings and box angles
# mirror too (heading -> 180 - heading, angle -> -angle).
name: heldout_dynamic_mirror
kind: literal
description: "held-out: dynamic mirrored left-right"
arena: [10, 10]
start: {x: 8.5, y: 1.5, heading_deg: 135}
goal: {x: 1.5, y: 8.5}
goal_tolerance: 0.15
obstacles:
  - name: start_east
    shape: box
    center: [6.9, 1.35]
    size: [0.6, 1.7]
  - name: start_north
    shape: polygon
    vertices: [[9.5, 3.6], [8.2, 3.7], [7.8, 3.3], [8.3, 2.9], [9.5, 2.9]]
  - name: start_front
    shape: circle
    center: [5.8, 4.2]
    radius: 0.7
  - name: target_south
    shape: box
    center: [1.2, 7]
    size: [1.6, 0.6]
  - name: target_west
    shape: polygon
    vertices: [[3.3, 9.4], [2.5, 9.6], [2.6, 8.4], [3.1, 8.3]]
dynamic_obstacles:
  - name: crosser
    path: [[6.5, 8], [2, 3.5]]
    radius: 0.25
    speed: 0.2
    mode: ping_pong
params: {}
