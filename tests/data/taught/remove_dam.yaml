# TAUGHT, NOT PLANNED: the job as it was found by hand before `dampath plan` (docs/plants.md,
# The whole job), kept as a fixture of the job runner's tests. The shipped, planned jobs
# are configs/jobs/ (`make jobs`).
# Removal of the nozzle dam installed by configs/install_dam.yaml, in the reverse order: the
# centre, then the sides. For each segment: reach its pre-seat pose (a planned transfer,
# empty), approach its face and take it (d_s = 1 mm), withdraw it to the pre-seat pose, carry
# it out (a planned transfer, holding it) to the pose in front of the manway it came in
# by, push it lengthwise into the manway for the crew to take, and back out. A removed segment
# leaves the scene when it is taken. SI units (m, rad, s); docs/plants.md, "The whole job".
robot: kaerot
scene: ../../../configs/plants/westinghouse_51.yaml
ik: ../../../configs/ik.yaml
rate_hz: 1000

start:                       # START where the installation ended, in front of the manway
  seed: [0.111199, 0.475650, 1.654003, -1.533059, -1.280412, -1.509484, -1.710359, 3.121211]

segments:                    # as in install_dam.yaml
  side_1: {payload: ../../../configs/dam_side_b.yaml, frame: nozzle, xyz: [-0.12557, -0.033646, 0.303], rpy: [1.570796, 0.0, -1.308997]}
  side_2: {payload: ../../../configs/dam_side_b.yaml, frame: nozzle, xyz: [0.12557, 0.033646, 0.303], rpy: [1.570796, 0.0, 1.832596]}
  centre: {payload: ../../../configs/dam_centre_b.yaml, frame: nozzle, xyz: [0.0, -0.0, 0.303], rpy: [1.570796, 0.0, 1.832596]}

transfer:
  velocity_scale: 0.5        # of each joint's velocity limit (docs/robot.md)
  acceleration: 1.0          # rad/s^2 (m/s^2 for the platform), ESTIMATE
  jerk: 5.0                  # rad/s^3 (m/s^3), ESTIMATE
  weight: 10.0               # posture term's weight
  margin: 0.01               # m beyond d_s for the planner's free configurations
  seed: 0

stages:
  # centre: seated at 105 deg; out through the manway turned 180 deg about its axis
  - name: centre reach
    segment: centre
    seated: [side_1, side_2, centre]
    transfer: [0.276862, -1.008141, 1.516848, -1.541222, -1.570795, -0.499147, -0.963396, 1.004773]   # the pre-seat configuration, empty
  - name: centre approach and take
    segment: centre
    seated: [side_1, side_2, centre]
    safety_distance: 0.001
    path:
      - {time: 0, frame: nozzle, xyz: [-0.064705, 0.241481, 0.125], rpy: [0.0, 0.0, 1.832596]}
      - {time: 3, frame: nozzle, xyz: [-0.064705, 0.241481, 0.258], rpy: [0.0, 0.0, 1.832596]}  # at the seated segment's face
  - name: centre withdraw
    segment: centre
    holds: centre
    seated: [side_1, side_2]
    safety_distance: 0.001
    path:
      - {time: 0, frame: nozzle, xyz: [-0.064705, 0.241481, 0.258], rpy: [0.0, 0.0, 1.832596]}
      - {time: 3, frame: nozzle, xyz: [-0.064705, 0.241481, 0.125], rpy: [0.0, 0.0, 1.832596]}  # pre-seat
  - name: centre carry out
    segment: centre
    holds: centre
    seated: [side_1, side_2]
    transfer: [0.328612, 0.477550, 1.126275, -2.071666, -1.408634, -1.677353, -1.677210, 1.916683]   # pulled out in front of the manway
  - name: centre into the manway
    segment: centre
    holds: centre
    seated: [side_1, side_2]
    path:
      - {time: 0, frame: manway, xyz: [0.045, -0.0, -0.6885], rpy: [-2.833303, 1.570796, 0.308289]}
      - {time: 3, frame: manway, xyz: [0.045, -0.0, -0.2385], rpy: [-2.833303, 1.570796, 0.308289]}  # lengthwise in the manway, for the crew to take
  - name: centre hand over
    segment: centre
    seated: [side_1, side_2]
    path:
      - {time: 0, frame: manway, xyz: [0.045, -0.0, -0.2385], rpy: [-2.833303, 1.570796, 0.308289]}
      - {time: 2, frame: manway, xyz: [0.045, -0.0, -0.6885], rpy: [-2.833303, 1.570796, 0.308289]}  # the crew has it; the gripper backs out
  # side_2: seated at 105 deg; out through the manway turned 180 deg about its axis
  - name: side_2 reach
    segment: side_2
    seated: [side_1, side_2]
    transfer: [0.000001, -0.888291, 1.693347, -1.076571, -1.383870, -1.457641, -0.327818, 2.057284]   # the pre-seat configuration, empty
  - name: side_2 approach and take
    segment: side_2
    seated: [side_1, side_2]
    safety_distance: 0.001
    path:
      - {time: 0, frame: nozzle, xyz: [0.162635, 0.281691, 0.125], rpy: [0.0, 0.0, 1.832596]}
      - {time: 3, frame: nozzle, xyz: [0.162635, 0.281691, 0.258], rpy: [0.0, 0.0, 1.832596]}  # at the seated segment's face
  - name: side_2 withdraw
    segment: side_2
    holds: side_2
    seated: [side_1]
    safety_distance: 0.001
    path:
      - {time: 0, frame: nozzle, xyz: [0.162635, 0.281691, 0.258], rpy: [0.0, 0.0, 1.832596]}
      - {time: 3, frame: nozzle, xyz: [0.162635, 0.281691, 0.125], rpy: [0.0, 0.0, 1.832596]}  # pre-seat
  - name: side_2 carry out
    segment: side_2
    holds: side_2
    seated: [side_1]
    transfer: [0.360500, 0.480807, 1.144443, -2.024630, -1.440176, -1.671472, -1.678358, 1.950601]   # pulled out in front of the manway
  - name: side_2 into the manway
    segment: side_2
    holds: side_2
    seated: [side_1]
    path:
      - {time: 0, frame: manway, xyz: [0.045, -0.02925, -0.6461], rpy: [-2.833303, 1.570796, 0.308289]}
      - {time: 3, frame: manway, xyz: [0.045, -0.02925, -0.1961], rpy: [-2.833303, 1.570796, 0.308289]}  # lengthwise in the manway, for the crew to take
  - name: side_2 hand over
    segment: side_2
    seated: [side_1]
    path:
      - {time: 0, frame: manway, xyz: [0.045, -0.02925, -0.1961], rpy: [-2.833303, 1.570796, 0.308289]}
      - {time: 2, frame: manway, xyz: [0.045, -0.02925, -0.6461], rpy: [-2.833303, 1.570796, 0.308289]}  # the crew has it; the gripper backs out
  # side_1: seated at 285 deg; out through the manway turned 120 deg about its axis
  - name: side_1 reach
    segment: side_1
    seated: [side_1]
    transfer: [0.000001, -0.862594, 0.384793, 1.327242, 0.823925, -1.186144, -2.807898, 2.561416]   # the pre-seat configuration, empty
  - name: side_1 approach and take
    segment: side_1
    seated: [side_1]
    safety_distance: 0.001
    path:
      - {time: 0, frame: nozzle, xyz: [-0.162635, -0.281691, 0.125], rpy: [0.0, 0.0, -1.308997]}
      - {time: 3, frame: nozzle, xyz: [-0.162635, -0.281691, 0.258], rpy: [0.0, 0.0, -1.308997]}  # at the seated segment's face
  - name: side_1 withdraw
    segment: side_1
    holds: side_1
    seated: []
    safety_distance: 0.001
    path:
      - {time: 0, frame: nozzle, xyz: [-0.162635, -0.281691, 0.258], rpy: [0.0, 0.0, -1.308997]}
      - {time: 3, frame: nozzle, xyz: [-0.162635, -0.281691, 0.125], rpy: [0.0, 0.0, -1.308997]}  # pre-seat
  - name: side_1 carry out
    segment: side_1
    holds: side_1
    seated: []
    transfer: [0.000001, 0.496096, 0.092973, 1.639902, 1.565584, -1.266908, -0.606345, 1.063689]   # pulled out in front of the manway
  - name: side_1 into the manway
    segment: side_1
    holds: side_1
    seated: []
    path:
      - {time: 0, frame: manway, xyz: [-0.002831, -0.053596, -0.6461], rpy: [-1.786106, 1.570796, 0.308289]}
      - {time: 3, frame: manway, xyz: [-0.002831, -0.053596, -0.1961], rpy: [-1.786106, 1.570796, 0.308289]}  # lengthwise in the manway, for the crew to take
  - name: side_1 hand over
    segment: side_1
    seated: []
    path:
      - {time: 0, frame: manway, xyz: [-0.002831, -0.053596, -0.1961], rpy: [-1.786106, 1.570796, 0.308289]}
      - {time: 2, frame: manway, xyz: [-0.002831, -0.053596, -0.6461], rpy: [-1.786106, 1.570796, 0.308289]}  # the crew has it; the gripper backs out

tolerances:
  position: 0.001            # m
  orientation: 0.001745      # rad (0.1 deg)
