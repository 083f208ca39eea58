# The segment of configs/dam_side.yaml held from the other end of its length (the grip
# mirrored): the grip the job search tried for the other roll range (docs/plants.md,
# The whole job).
# A side segment of the three-section nozzle dam (configs/dam_centre.yaml): the part of the
# 0.777 m disc beyond a chord 0.13 m off its centre, a D-shaped plate 0.732 m long and
# 0.259 m wide, 0.05 m thick. Both side segments are this one, turned half a turn about the
# nozzle axis. SI units (m, rad); sizes are ESTIMATES (docs/plants.md, The dam).
name: dam_side_b
outline:                    # (x, z): the chord on z = 0, the arc above it
  - [0.3661, 0.0000]
  - [0.3419, 0.0545]
  - [0.3096, 0.1047]
  - [0.2700, 0.1493]
  - [0.2241, 0.1874]
  - [0.1729, 0.2179]
  - [0.1176, 0.2403]
  - [0.0595, 0.2539]
  - [0.0000, 0.2585]
  - [-0.0595, 0.2539]
  - [-0.1176, 0.2403]
  - [-0.1729, 0.2179]
  - [-0.2241, 0.1874]
  - [-0.2700, 0.1493]
  - [-0.3096, 0.1047]
  - [-0.3419, 0.0545]
  - [-0.3661, 0.0000]
thickness: 0.05
# Face grip 0.14 m from the other end of the chord than dam_side.yaml's, 0.10 m from it.
xyz: [-0.23, 0.10, 0.045]
rpy: [1.5707963, 0.0, 0.0]
# kg: aluminium 6061 (2.7 g/cm^3) over the outline and thickness, as dampath.dam.cut_dam gives
# it; the material is an ESTIMATE (docs/plants.md, The dam)
mass: 18.53
