# Held-out (never tuned on): utrap.yaml mirrored left-right (x -> 10 - x):
# start, goal, every obstacle and every mover path mirror; headings and box angles
# mirror too (heading -> 180 - heading, angle -> -angle).
name: heldout_utrap_mirror
kind: literal
description: "held-out: utrap mirrored left-right"
arena: [10, 10]
start: {x: 8.5, y: 1.5, heading_deg: 135}
goal: {x: 3, y: 6.6}
goal_tolerance: 0.15
obstacles:
  - name: u_west
    shape: box
    center: [4.25, 6.35]
    size: [0.5, 2.7]
  - name: u_south
    shape: polygon
    vertices: [[4.5, 5.55], [1.5, 5.55], [1.5, 5], [4.5, 5]]
  - name: u_east
    shape: polygon
    vertices: [[1.9, 7.6], [1.4, 7.7], [1.5, 5.4], [2, 5.4]]
dynamic_obstacles: []
params: {}
