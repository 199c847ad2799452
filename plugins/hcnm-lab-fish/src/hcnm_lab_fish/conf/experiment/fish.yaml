# @package _global_
# Sec. 4.3, Fig. 18: HCNM in the fish pond with the particle robot and with the robotic
# fish, 20 seeds each, as one multirun:  python -m hcnm_lab +experiment=fish
# The figure of navigation error per round for both ends the report:
#   python -m hcnm_lab.report --experiment fish --out report
# (or python -m hcnm_lab_fish.navigation re-runs the same 40 jobs, composed from this file).
defaults:
  - override /env: fishpond
  - override /subtasks: pond
  - override /learner: hcnm

experiment:
  name: fish

# The particle is the fish without its body: both robots are 0.1 m wide, swim at the
# fish's mean speed and turn at its rate; only the fish has the 0.3 m body and the wave.
robot:
  radius: 0.05
  speed: 0.1
  turn_rate_deg_s: 90.0
  d_s: 0.05

# HCNM as it learns every scene from scratch (its tuned defaults: the paper's lambda 0.9,
# Sec. 4.2.1). 0.95 is the paper's lambda for going on after the static scene (transfer).

# The paper's rule in the pond (Sec. 4.3): "If the robot fish touches a wall, touches
# obstacles, or arrives at its destination, the experiment ends": a touch ends the round,
# for the fish and the particle alike. sim.recovery=wait_clear is the robot's reading
# (put back where the behaviour began), one override away (docs/choices.md).
sim:
  recovery: end

hydra:
  mode: MULTIRUN
  sweeper:
    params:
      robot: disk,fish
      seed: range(20)
