# One nozzle-dam segment, a plate held at the robot's tool frame. SI units (m, rad).
# The gripper holds it at the middle of one short edge; the plate's length lies along the tool
# z axis (the approach direction), so that it passes the manway lengthwise.
name: dam_segment
size: [0.30, 0.06, 0.75]    # along tool x, y, z: width, thickness, length (estimate)
xyz: [0.0, 0.0, 0.395]      # plate centre in the tool frame: 0.02 m gap + half the length
rpy: [0.0, 0.0, 0.0]
