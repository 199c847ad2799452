# Held-out (never tuned on): a bent corridor. An L-shaped wall (two overlapping boxes)
# runs from the west wall east to x = 6.7 at y = 3.2 and from there north to the north
# wall, so the robot must leave the start corner eastwards below it, turn north round its
# corner and come up the 3.3 m wide corridor on the east side, where a pillar splits the
# way (1.0 m west of it, 1.3 m east of it). Every gap is >= 1.0 m edge to edge.
name: heldout_bent_corridor
kind: literal
description: "held-out: an L-shaped wall; east below it, then north up a corridor past a pillar"
arena: [10.0, 10.0]
start: {x: 1.5, y: 1.5, heading_deg: 45.0}
goal: {x: 8.5, y: 8.5}
goal_tolerance: 0.15
obstacles:
  - name: bend_south
    shape: box
    center: [3.35, 3.2]
    size: [6.7, 0.4]
  - name: bend_north
    shape: box
    center: [6.5, 6.6]
    size: [0.4, 6.8]
  - name: corridor_pillar
    shape: circle
    center: [8.2, 5.2]
    radius: 0.5
  - name: corner_block
    shape: polygon
    vertices: [[8.6, 1.9], [9.4, 2.1], [9.2, 2.8], [8.7, 2.6]]
dynamic_obstacles: []
params: {}
