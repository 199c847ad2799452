# The engine tests' scene of polygon movers (tests/test_event_engine.py): a cart (a box
# that turns with its heading) crossing the start-goal line as mixed's disk does, an
# L-shaped sweeper that keeps its axes and follows a timetable, and a disk beside them.
name: polygon_movers
kind: literal
description: "test scene: a turning box, a non-rotating L on a timetable and a disk"
arena: [10.0, 10.0]
start: {x: 1.5, y: 1.5, heading_deg: 45.0}
goal: {x: 8.5, y: 8.5}
goal_tolerance: 0.15
obstacles:
  - name: right
    shape: box
    center: [8.05, 4.7]
    size: [0.6, 1.8]
    angle_deg: 15.0
  - name: left
    shape: circle
    center: [4.8, 8.0]
    radius: 0.55
dynamic_obstacles:
  - name: cart
    path: [[1.3, 5.2], [5.2, 1.3]]
    body: {shape: box, size: [0.9, 0.35]}
    speed: 0.2
  - name: sweeper
    path: [[3.0, 7.5], [7.5, 3.0]]
    body:
      shape: polygon
      vertices: [[-0.4, -0.3], [0.4, -0.3], [0.4, -0.05], [-0.15, -0.05], [-0.15, 0.4], [-0.4, 0.4]]
      rotate: false
    speeds: [0.25]
    pauses: [1.0, 2.0]
    phase: 0.3
  - name: disk
    path: [[6.0, 9.0], [6.0, 6.8]]
    radius: 0.25
    speed: 0.2
params: {}
