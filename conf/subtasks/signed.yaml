# Sensing, discretization and sub-task selection (docs/model.md §2-3). Default: theta is signed
# {left, zero, right}, so a learner can tell which way to turn.
# Merged after this file: the learner's own sensing thresholds, where its tuner study chose them
# (python -m hcnm_lab.tune learner=<name> search=sensing --validate writes
# conf/subtasks/tuned/<learner>.yaml; docs/tuning.md): they replace d_near_static and
# d_near_dynamic below for that learner. The values below are the hand-set ones, for a
# learner without a study (a plugin's); the paper's reading is
# subtasks.d_near_static=null subtasks.d_near_dynamic=null (every sector N within d_m).
defaults:
  - _self_
  - optional tuned@_here_: ${learner}
name: signed
rules: priority          # near mover -> dynamic; near static -> static; else target
theta: signed            # signed | binary (the paper's literal {zero, not zero})
theta_zero_deg: 10.0     # |theta| <= this reads as zero
sensor_range: 2.0        # m; nothing in range reads as the range
d_m: 0.9                 # m, maximum safe distance (Sec. 4.2.1): sector N when <= d_m
# Hand-set (docs/model.md: every sector N when <= d_m = 0.9). N threshold of the static sectors and
# the range of the static e_obs term. At 0.9 the pocket around the static scene's start
# reads all-N and e_obs punishes every move through its 1.2 m gaps: HCNM converged in
# 50% of runs there (10 seeds), 95% at 0.5 (20 seeds). Moving obstacles: at 0.5 they
# are noticed too late (mixed: 0% converged); see d_near_dynamic. Shared by all learners.
d_near_static: 0.5
# Hand-set (docs/model.md: d_m = 0.9). N threshold of the mover sectors and range of the mover
# e_obs term. A mover closes at up to 0.4 m/s and leaving its 0.6 m-wide corridor takes
# the robot ~3-4 s of behaviours, so at 0.9 m it is noticed too late. Converged in mixed /
# dynamic, 100 seeds each, 0.9 -> 1.5: HCNM 85/92 -> 93/91 (seeds 5000-5099, where 1.2
# gave 89/95 and 1.8 90/92), 79/91 -> 90/94 (6000-6099), 83/93 -> 94/93 (7000-7099);
# HRLM 72/85 -> 80/76, 65/76 -> 78/88, 66/84 -> 75/78; CNM (6000-, 7000-7099) 6/2 ->
# 9/3, 10/4 -> 11/5.
d_near_dynamic: 1.5
# Option, off (issue 12, not adopted): static sectors graded F / N / VN ("very near",
# within d_very_near_static; null: d_near_static / 2), for every learner alike. Tuning
# seeds 100000-100019, converged, default -> 3 levels (VN null / 0.3 m): HCNM static
# 100 -> 70 / 85%, dynamic 95 -> 60 / 75%, mixed 95 -> 100 / 85%, utrap 95 -> 80 / 100%,
# heldout_gap_mover 65 -> 55 / 35%, heldout_timed_door 40 -> 5 / 20%; HRLM 95 -> 65 / 75,
# 95 -> 50 / 50, 85 -> 100 / 90, 95 -> 95 / 95, 50 -> 20 / 20, 45 -> 25 / 25%. The pond
# (subtasks=pond) did not gain either (docs/plugins.md).
static_levels: 2         # 2: F / N (the paper) | 3: F / N / VN
# Eq. 21 (and 22): each sector graded by its own distance (per_sector), or all three by
# the least of them as the paper writes it (min); docs/choices.md
sectors: per_sector
d_very_near_static: null # m, the VN threshold with static_levels 3 (null: d_near_static / 2)
target_near: 1.0         # m; d_r_tar is N when <= this
theta_ds_deg: 60.0       # Eq. 23: danger when |theta_d| >= this
danger: heading          # theta_d feature: heading (Eq. 23) | course (on a collision course)
course_clearance: 0.3    # m; course: danger when the closest approach's clearance is below
course_horizon_s: 5.0    # s; course: how far ahead the closest approach is looked for
front_half_deg: 30.0     # front sector |angle| <= 30 deg
side_deg: 90.0           # side sectors 30..90 deg
# Options, off (not adopted): measured on seeds 200-299 with movers N within 0.9 m,
# converged in mixed / dynamic (then default 90 / 94% HCNM, 69 / 82% HRLM). Movers in
# mixed mostly hit from behind-left, outside the 90-degree sectors; sensing them there
# keeps the robot in dynamic avoidance, where it dithers on the danger flag:
# mover_side_deg 180 HCNM 22 / 91% (static 98%, utrap 98%), HRLM 36 / 83%; 120 HCNM
# 77 / 94%. danger: course HCNM 74 / 93%, HRLM 62 / 83%; with mover_side_deg 180 HCNM
# 19 / 91%. With d_near_dynamic 1.5 (seeds 5000-5099, HCNM, default 93 / 91%):
# mover_side_deg 120 86 / 94%, 180 45 / 95%.
mover_side_deg: null     # side sectors for movers (null: side_deg); 180 senses a mover behind
walls_are_obstacles: true
