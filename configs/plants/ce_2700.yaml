# A Combustion Engineering-type channel head (the steam generator of CE's 2700 MWt two-loop
# plants, Calvert Cliffs class), inlet (hot-leg) plenum, with the KAEROT on its tube-sheet
# anchor. SI units: metres and radians. World frame: origin at the bowl centre on the lower
# face of the tube sheet, z up, x into the working plenum. Every value names its source;
# "ESTIMATE" marks one no public source gives, with the range believed and why. Sources in
# full: docs/plants.md. [HRTD] is the NRC HRTD CE Technology Manual, section 2.3 "Steam
# Generators" (ML11251A016), table 2.3.4, read through a secondary summary.
builder: channel_head

robot:
  # Tube-sheet anchor and mast as in westinghouse_51.yaml; where, in the plenum: ESTIMATE
  base_xyz: [0.5, -0.1, -0.2]
  base_rpy: [3.14159265, 0.0, -0.07]
  home: [0.0, 0.94, 1.38, -1.25, -1.46, -1.07, -1.82, 1.25]
  mount:
    boxes:
      anchor: {size: [0.30, 0.30, 0.06], xyz: [0.0, 0.0, -0.17]}
      mast: {size: [0.08, 0.08, 0.74], xyz: [0.0, 0.0, 0.23]}
    riders: [carriage, link1]
    anchor: [0.0, 0.0, -0.2]          # the anchor's face on the tube sheet (base frame, m)
    anchor_moment: 1250.0             # N m the tube-end grippers bear: ESTIMATE (no public
                                      # rating): the largest moment of the arm holding the
                                      # 26 kg centre segment, 985 N m over 20,000 random
                                      # configurations, times 1.25 (docs/robot.md, Loads)

geometry:
  bowl:
    inner_radius: 1.95        # ESTIMATE 1.9 to 2.0 m: [HRTD] "Lower shell OD 165 inches"
                              # (4.19 m) less a wall of about 0.15 to 0.2 m
    wall_thickness: 0.10

  tube_sheet:
    thickness: 0.58           # ESTIMATE 0.53 to 0.66 m (21 to 26 in); no public figure
    tube_end_layer: 0.025     # ESTIMATE 0 to 25 mm (tubes 3/4 in OD [HRTD]; plugs proud)

  divider_plate:
    thickness: 0.05           # ESTIMATE 38 to 64 mm

  manway:
    bore_diameter: 0.406      # [HRTD] "Primary manways 2 x 16 in ID"
    length: 0.35              # ESTIMATE 0.25 to 0.4 m: pad of 1 1/2 x 10 in studs (NRC IN
                              # 82-06, Maine Yankee: "1 1/2 x 10 inch studs")
    azimuth: -0.698           # ESTIMATE: -40 deg about z from +x
    elevation: -0.436         # ESTIMATE: 25 deg below the tube sheet
    wall_thickness: 0.30

  nozzle:                     # the inlet nozzle, near the bottom of the head, pointing down
    bore_diameter: 1.067      # [HRTD] "Inlet nozzle 1 x 42 in ID"
    length: 0.80              # ESTIMATE 0.5 to 1.0 m
    azimuth: 0.0              # ESTIMATE: in the plenum's middle plane
    elevation: -1.047         # ESTIMATE: 60 deg below the tube sheet (60 to 90 deg: near
                              # the bottom, pointing nearly down)
    wall_thickness: 0.25
    cone:                     # frusto-conical, then cylindrical (EP 0488639 A1, [0002])
      mouth_diameter: 1.35    # ESTIMATE 1.27 to 1.52 m (50 to 60 in)
      length: 0.30            # ESTIMATE 0.2 to 0.4 m
    ring:
      depth: 0.40             # ESTIMATE: 0.1 m past the cone, in the cylindrical portion
      width: 0.025
      thickness: 0.02

  facet_tolerance: 0.003
