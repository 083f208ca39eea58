# The nozzle-dam job planned for the CE preset (configs/plants/ce_2700.yaml):
# `dampath plan configs/plans/ce_2700.yaml --out configs/jobs/ce_2700` (or
# `make jobs`) writes the install and removal jobs that `make demo` runs. SI units (m, rad,
# s); docs/scenario.md, "Plans", gives every field and its default.
robot: kaerot
scene: ../plants/ce_2700.yaml
ik: ../ik.yaml              # no margin from the joint limits (with ../ik_job.yaml, 2 deg and 5 mm, infeasible: docs/plants.md)
rate_hz: 1000

dam:
  cut:                       # cut from the nozzle's bore (docs/plants.md, The dam)
    segments: 5              # the 42 in bore in 5: the heaviest plate 29.5 kg (in 3: the
                             # centre 48.5 kg, past joint 7's and the platform's effort
                             # limits, docs/robot.md, Loads)
    thickness: 0.05          # m, ESTIMATE
    seal_gap: 0.005          # m radial, to the bore
    joint_gap: 0.003         # m at each chord

grip: {from_end: 0.14, pad: 0.02}     # m: from the plate's end; the gripper's pad (ESTIMATES)
handover: {depth: 0.40, pull_out: 0.45, rolls: 12}   # the crew's hand-over at the manway
seat: {standoff: 0.002, pre_seat: 0.133, rolls: 24, approach: [0.25, 0.35, 0.45]}
safety: {insert: 0.001}      # m: d_s of insertion and withdrawal (the seal's gap is 5 mm);
                             # the carry's is the IK file's (0.02 m)
times: {pull_out: 2, carry: 4, approach: 2, insert: 3, release: 3, into_manway: 3, hand_over: 2}

transfer:
  velocity_scale: 0.5        # of each joint's velocity limit (docs/robot.md)
  acceleration: 1.0          # rad/s^2 (m/s^2 for the platform), ESTIMATE
  jerk: 5.0                  # rad/s^3 (m/s^3), ESTIMATE
  weight: 10.0
  margin: 0.01               # m beyond d_s for the planner's free configurations

search: {seed: 0, rate_hz: 200, ik_seeds: 16, configurations: 2, transfer_seeds: 2}
