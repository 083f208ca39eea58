# IK settings for a planned job that keeps a stated margin from the hard joint limits
# (Table 2): configs/ik.yaml's, and 2 deg and 5 mm that every tick keeps and a plan's
# verification requires. Name it as a PLAN.yaml's `ik`. For their estimated mount neither
# preset has a plan with it (docs/plants.md, The whole job); the plant of boxes of
# tests/slot_plant.py has. SI units: m, rad, s.
weights:                 # diagonal weight matrix M of eqs. (12)-(13)
  revolute: 1.0          # s^2/rad^2
  prismatic: 1.0         # s^2/m^2
objective:               # H of eq. (17)
  k_h: 5.0               # 1/s
  manipulability_weight: 1.0
  potential_weight: 1.0e-4   # m^2, c of c / |P - P_dam|^2
  potential_points:
    - {frame: link3}
    - {frame: link4}
    - {frame: link5}
task:
  gain: 10.0             # 1/s on the pose error
joint_limits:
  gain: 0.5              # fraction of the gap to a limit a tick may close
  margin_rad: 0.0349     # 2 deg inside each revolute joint's limits
  margin_m: 0.005        # 5 mm inside the platform's
distances:
  safety_distance: 0.02  # m
  detection_distance: 0.10
  seam_band: 0.005       # m: neighbours of the nearest solid within this also get dampers
  coherence_margin: 0.02 # m: what a skipped solid or pair must keep (docs/scene.md)
  gain: 0.5
solver:
  name: daqp             # any installed qpsolvers backend: daqp; proxqp, osqp (extra "solvers"); quadprog
  active_tolerance: 1.0e-7
  slack_weight: 1.0e6
  max_iterations: 50     # the working-set method: BASIC solves per tick at most
