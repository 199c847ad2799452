# Held-out (never tuned on): a cluttered field. Nine small obstacles of the three shapes
# scattered between start and goal, so that no straight run is longer than a few metres;
# every gap between two of them, or between one and a wall, is >= 0.9 m edge to edge
# (passable for the 0.5 m disk with d_s 0.1 m) or they do not face each other.
name: heldout_clutter
kind: literal
description: "held-out: nine small obstacles scattered across the way"
arena: [10.0, 10.0]
start: {x: 1.5, y: 1.5, heading_deg: 45.0}
goal: {x: 8.5, y: 8.5}
goal_tolerance: 0.15
obstacles:
  - {name: c1, shape: circle, center: [3.0, 3.0], radius: 0.4}
  - {name: c2, shape: circle, center: [5.0, 4.0], radius: 0.35}
  - {name: c3, shape: circle, center: [4.0, 6.0], radius: 0.45}
  - {name: c4, shape: circle, center: [6.5, 6.3], radius: 0.4}
  - {name: c5, shape: circle, center: [7.8, 4.3], radius: 0.35}
  - {name: b1, shape: box, center: [2.0, 5.2], size: [0.5, 0.8], angle_deg: 30.0}
  - {name: b2, shape: box, center: [6.0, 2.2], size: [0.8, 0.4], angle_deg: -20.0}
  - {name: b3, shape: box, center: [5.4, 8.0], size: [0.6, 0.6], angle_deg: 45.0}
  - {name: t1, shape: polygon, vertices: [[7.3, 7.2], [8.0, 7.1], [7.6, 7.8]]}
dynamic_obstacles: []
params: {}
