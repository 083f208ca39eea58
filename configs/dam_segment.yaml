# One nozzle-dam segment, a plate held at the robot's tool frame. SI units (m, rad).
# The gripper (tool z) holds one long edge, 0.125 m from the plate's near end: the plate's
# length lies along tool x and its width along tool z. So the plate can go lengthwise into the
# manway with the gripper beside it in the bowl, and lie flat across the nozzle with the
# wrist beside the nozzle's axis rather than beyond its rim.
name: dam_segment
size: [0.75, 0.06, 0.30]    # along tool x, y, z: length, thickness, width (estimate)
xyz: [0.25, 0.0, 0.17]      # plate centre in the tool frame: 0.02 m gap + half the width
rpy: [0.0, 0.0, 0.0]
