# The signed sub-task rules (conf/subtasks/signed.yaml) with distances scaled to the 3 m x
# 2 m pond: with d_m = 0.9 m nearly every pose in the pond would read "obstacle near".
name: pond
rules: priority
theta: signed
theta_zero_deg: 10.0
sensor_range: 1.0        # m; half the pond's height
d_m: 0.3                 # m; one body length of the fish (> d_s)
target_near: 0.5         # m
theta_ds_deg: 60.0
front_half_deg: 30.0
side_deg: 90.0
walls_are_obstacles: true
sectors: per_sector      # Eq. 21: per sector, or min (the paper's formula); docs/choices.md
# As conf/subtasks/signed.yaml's, with the paper's N thresholds (d_m) and no option on:
d_near_static: null      # static N within d_m
d_near_dynamic: null     # mover N within d_m
static_levels: 2         # F / N (the paper)
d_very_near_static: null
danger: heading          # Eq. 23
course_clearance: 0.3    # m (danger: course only)
course_horizon_s: 5.0    # s (danger: course only)
mover_side_deg: null     # side_deg
