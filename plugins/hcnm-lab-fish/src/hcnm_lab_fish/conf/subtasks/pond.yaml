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
