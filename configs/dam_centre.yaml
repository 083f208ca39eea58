# The centre segment of a three-section nozzle dam for a 31 in (0.787 m) nozzle (EP 0488639 A1:
# a "multi-section nozzle dam"); the two side segments are configs/dam_side.yaml. Together
# they cover a disc of 0.777 m (a 5 mm radial gap to the bore for the seal): this segment is
# the disc's middle strip, 0.254 m wide (a 3 mm joint to each side segment, whose chords lie
# 0.13 m off the centre), its ends on the circle. SI units (m, rad). Sizes are
# ESTIMATES (docs/plants.md, The dam): a 0.254 m wide, 0.05 m thick plate passes the 16 in
# manway lengthwise (cross-section diagonal 0.259 m < 0.406 m).
name: dam_centre
outline:                    # corners (x, z) in the plate's frame: x along its length
  - [0.3672, -0.1270]
  - [0.3792, -0.0847]
  - [0.3862, -0.0423]
  - [0.3885, 0.0000]
  - [0.3862, 0.0423]
  - [0.3792, 0.0847]
  - [0.3672, 0.1270]
  - [-0.3672, 0.1270]
  - [-0.3792, 0.0847]
  - [-0.3862, 0.0423]
  - [-0.3885, 0.0000]
  - [-0.3862, -0.0423]
  - [-0.3792, -0.0847]
  - [-0.3672, -0.1270]
thickness: 0.05
# The gripper holds the plate's face (tool z along its normal), 0.14 m from one end: the
# plate's frame is 0.25 m along tool x and 0.045 m along tool z (a 0.02 m gripper pad plus
# half the thickness); its y (the normal) is the tool's z.
xyz: [0.25, 0.0, 0.045]
rpy: [1.5707963, 0.0, 0.0]
# kg: aluminium 6061 (2.7 g/cm^3) over the outline and thickness, as dampath.dam.cut_dam gives
# it; the material is an ESTIMATE (docs/plants.md, The dam)
mass: 26.13
