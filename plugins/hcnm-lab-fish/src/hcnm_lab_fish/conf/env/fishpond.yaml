# Figs. 15-16 of the paper: the 3 m x 2 m fish pond (Sec. 4.3) with four static obstacles
# and one dynamic obstacle; the fish starts in the lower right corner and swims to the
# upper left. The paper gives no coordinates, so the layout is ours: one rock sits on the
# straight start-goal line, a second next to it blocks the direct way to the goal, a plate
# hanging from the north wall screens the goal from the east, a third rock sits in the
# upper right; a floating ball drifts back and forth across the way out of the start
# corner. The gaps are sized for a fish (0.1 m wide, 0.3 m long); the 0.5 m disk of
# robot=disk only just fits round the left rock, so +experiment=fish runs the disk at the
# fish's width (the paper's "particle").
# Changed (issue 14): the plate used to reach down to y = 1.3, leaving a 0.17 m gap to the
# left rock right on the bearing to the goal: narrower than the 0.2 m a 0.1 m wide body
# needs with d_s = 0.05 m on both sides, so it looked open but was closed, a trap of our
# layout, not of the paper's. The plate now ends at y = 1.5 (0.5 m long instead of 0.7 m),
# still east of the goal (y 1.6), and the gap is 0.37 m: passable, with room to turn.
name: fishpond
kind: literal
description: "Figs. 15-16: 3 m x 2 m pond, four static obstacles, one dynamic; start lower right, target upper left"
arena: [3.0, 2.0]
start: {x: 2.6, y: 0.4, heading_deg: 150.0}
goal: {x: 0.4, y: 1.6}
goal_tolerance: 0.15
obstacles:
  - name: midline_rock      # on the straight start-goal line
    shape: box
    center: [1.6, 0.95]
    size: [0.35, 0.35]
    angle_deg: 45.0
  - name: upper_right_rock
    shape: circle
    center: [2.2, 1.35]
    radius: 0.15
  - name: left_rock         # blocks the direct way to the goal
    shape: circle
    center: [0.9, 0.95]
    radius: 0.18
  - name: goal_screen       # a plate east of the goal, hanging from the north wall
    shape: box
    center: [0.85, 1.75]
    size: [0.1, 0.5]
dynamic_obstacles:
  - name: drifter           # a floating ball crossing the way out of the start corner
    path: [[2.2, 0.2], [2.2, 1.0]]
    radius: 0.08
    speed: 0.05
    mode: ping_pong
params: {}
