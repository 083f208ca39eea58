# TAUGHT, NOT PLANNED: the job as it was found by hand before `dampath plan` (docs/plants.md,
# The whole job), kept as a fixture of the job runner's tests. The shipped, planned jobs
# are configs/jobs/ (`make jobs`).
# The whole nozzle-dam job: install the three segments of the dam (configs/dam_centre.yaml:
# a centre strip and two D-shaped sides) in the Westinghouse preset's outlet nozzle, in a
# crew's order: the two sides, then the centre between them. For each segment: take it at the
# manway (the crew hands it in, lengthwise), carry it to the pre-seat pose in front of the
# seat, insert it (the last 0.133 m at d_s = 1 mm: the seal's gap to the bore is 5 mm),
# release it and withdraw, and return (a planned joint-space transfer) to take the next.
# Each seated segment is part of the scene from its release on. SI units (m, rad, s).
# docs/plants.md, "The whole job", gives how the rolls, grips and transfers were chosen.
robot: kaerot
scene: ../../../configs/plants/westinghouse_51.yaml
ik: ../../../configs/ik.yaml
rate_hz: 1000

start:                       # START at the first pose: side_1 held at the manway
  seed: [0.499999, 0.341561, -0.809433, 1.752826, 1.421776, -0.694714, -1.144839, 0.010921]

segments:                    # each segment's payload, and its frame's pose seated
  side_1: {payload: ../../../configs/dam_side_b.yaml, frame: nozzle, xyz: [-0.12557, -0.033646, 0.303], rpy: [1.570796, 0.0, -1.308997]}
  side_2: {payload: ../../../configs/dam_side_b.yaml, frame: nozzle, xyz: [0.12557, 0.033646, 0.303], rpy: [1.570796, 0.0, 1.832596]}
  centre: {payload: ../../../configs/dam_centre_b.yaml, frame: nozzle, xyz: [0.0, -0.0, 0.303], rpy: [1.570796, 0.0, 1.832596]}

transfer:                    # the returns: planned in joint space, followed by the tick
  velocity_scale: 0.5        # of each joint's velocity limit (docs/robot.md)
  acceleration: 1.0          # rad/s^2 (m/s^2 for the platform), ESTIMATE
  jerk: 5.0                  # rad/s^3 (m/s^3), ESTIMATE
  weight: 10.0               # posture term's weight
  margin: 0.01               # m beyond d_s for the planner's free configurations
  seed: 0

stages:
  # side_1: dam_side_b.yaml, taken at the manway turned 120 deg about its axis, seated at 285 deg
  - name: side_1 take and carry
    segment: side_1
    holds: side_1
    seated: []
    path:
      - {time: 0, frame: manway, xyz: [-0.002831, -0.053596, -0.1961], rpy: [-1.786106, 1.570796, 0.308289]}  # held by its face, lengthwise in the manway, tip 0.40 m in
      - {time: 2, frame: manway, xyz: [-0.002831, -0.053596, -0.6461], rpy: [-1.786106, 1.570796, 0.308289]}  # pulled 0.45 m out along the manway axis
      - {time: 6, frame: nozzle, xyz: [-0.162635, -0.281691, -0.325], rpy: [0.0, 0.0, -1.308997]}  # over the nozzle, 0.45 m before the pre-seat pose
      - {time: 8, frame: nozzle, xyz: [-0.162635, -0.281691, 0.125], rpy: [0.0, 0.0, -1.308997]}  # pre-seat: the plate 0.17 m into the nozzle, coaxial
  - name: side_1 insert
    segment: side_1
    holds: side_1
    seated: []
    safety_distance: 0.001
    path:
      - {time: 0, frame: nozzle, xyz: [-0.162635, -0.281691, 0.125], rpy: [0.0, 0.0, -1.308997]}
      - {time: 3, frame: nozzle, xyz: [-0.162635, -0.281691, 0.258], rpy: [0.0, 0.0, -1.308997]}  # seated: 2 mm over the seat's face
  - name: side_1 release and withdraw
    segment: side_1
    seated: [side_1]
    safety_distance: 0.001
    path:
      - {time: 0, frame: nozzle, xyz: [-0.162635, -0.281691, 0.258], rpy: [0.0, 0.0, -1.308997]}
      - {time: 3, frame: nozzle, xyz: [-0.162635, -0.281691, 0.125], rpy: [0.0, 0.0, -1.308997]}
  - name: side_1 return
    segment: side_1
    seated: [side_1]
    transfer: [0.005224, 0.479396, 1.570959, -1.139186, -1.570795, -1.508228, -1.705674, 3.141592]
  # side_2: dam_side_b.yaml, taken at the manway turned 180 deg about its axis, seated at 105 deg
  - name: side_2 take and carry
    segment: side_2
    holds: side_2
    seated: [side_1]
    path:
      - {time: 0, frame: manway, xyz: [0.045, -0.02925, -0.1961], rpy: [-2.833303, 1.570796, 0.308289]}  # held by its face, lengthwise in the manway, tip 0.40 m in
      - {time: 2, frame: manway, xyz: [0.045, -0.02925, -0.6461], rpy: [-2.833303, 1.570796, 0.308289]}  # pulled 0.45 m out along the manway axis
      - {time: 6, frame: nozzle, xyz: [0.162635, 0.281691, -0.125], rpy: [0.0, 0.0, 1.832596]}  # over the nozzle, 0.25 m before the pre-seat pose
      - {time: 8, frame: nozzle, xyz: [0.162635, 0.281691, 0.125], rpy: [0.0, 0.0, 1.832596]}  # pre-seat: the plate 0.17 m into the nozzle, coaxial
  - name: side_2 insert
    segment: side_2
    holds: side_2
    seated: [side_1]
    safety_distance: 0.001
    path:
      - {time: 0, frame: nozzle, xyz: [0.162635, 0.281691, 0.125], rpy: [0.0, 0.0, 1.832596]}
      - {time: 3, frame: nozzle, xyz: [0.162635, 0.281691, 0.258], rpy: [0.0, 0.0, 1.832596]}  # seated: 2 mm over the seat's face
  - name: side_2 release and withdraw
    segment: side_2
    seated: [side_1, side_2]
    safety_distance: 0.001
    path:
      - {time: 0, frame: nozzle, xyz: [0.162635, 0.281691, 0.258], rpy: [0.0, 0.0, 1.832596]}
      - {time: 3, frame: nozzle, xyz: [0.162635, 0.281691, 0.125], rpy: [0.0, 0.0, 1.832596]}
  - name: side_2 return
    segment: side_2
    seated: [side_1, side_2]
    transfer: [0.104647, 0.474233, 1.667039, -1.539625, -1.266737, -1.506068, -1.710374, 3.141592]
  # centre: dam_centre_b.yaml, taken at the manway turned 180 deg about its axis, seated at 105 deg
  - name: centre take and carry
    segment: centre
    holds: centre
    seated: [side_1, side_2]
    path:
      - {time: 0, frame: manway, xyz: [0.045, -0.0, -0.2385], rpy: [-2.833303, 1.570796, 0.308289]}  # held by its face, lengthwise in the manway, tip 0.40 m in
      - {time: 2, frame: manway, xyz: [0.045, -0.0, -0.6885], rpy: [-2.833303, 1.570796, 0.308289]}  # pulled 0.45 m out along the manway axis
      - {time: 8, frame: nozzle, xyz: [-0.064705, 0.241481, -0.225], rpy: [0.0, 0.0, 1.832596]}  # over the nozzle, 0.35 m before the pre-seat pose (a 6 s carry: joint 2 stays within 1.5 rad/s)
      - {time: 10, frame: nozzle, xyz: [-0.064705, 0.241481, 0.125], rpy: [0.0, 0.0, 1.832596]}  # pre-seat: the plate 0.17 m into the nozzle, coaxial
  - name: centre insert
    segment: centre
    holds: centre
    seated: [side_1, side_2]
    safety_distance: 0.001
    path:
      - {time: 0, frame: nozzle, xyz: [-0.064705, 0.241481, 0.125], rpy: [0.0, 0.0, 1.832596]}
      - {time: 3, frame: nozzle, xyz: [-0.064705, 0.241481, 0.258], rpy: [0.0, 0.0, 1.832596]}  # seated: 2 mm over the seat's face
  - name: centre release and withdraw
    segment: centre
    seated: [side_1, side_2, centre]
    safety_distance: 0.001
    path:
      - {time: 0, frame: nozzle, xyz: [-0.064705, 0.241481, 0.258], rpy: [0.0, 0.0, 1.832596]}
      - {time: 3, frame: nozzle, xyz: [-0.064705, 0.241481, 0.125], rpy: [0.0, 0.0, 1.832596]}
  - name: centre return
    segment: centre
    seated: [side_1, side_2, centre]
    transfer: [0.104647, 0.474233, 1.667039, -1.539625, -1.266737, -1.506068, -1.710374, 3.141592]

tolerances:
  position: 0.001            # m
  orientation: 0.001745      # rad (0.1 deg)
