# A Westinghouse-type channel head (Model 51 class), outlet plenum (the cold side: its nozzle
# meets the crossover leg to the pump), with the KAEROT on its tube-sheet anchor. SI units:
# metres and radians. World frame: origin at the bowl centre on
# the lower face of the tube sheet, z up, x into the working plenum (the divider plate lies in
# the y-z plane). Every value names its source; "ESTIMATE" marks one no public source gives,
# with the range believed and why. docs/plants.md holds the table and the sources in full.
builder: channel_head

robot:
  # The KAEROT hangs from an anchor gripping tube ends, its platform a vertical mast: the
  # arrangement of tube-sheet-mounted channel-head robots (US 2004/0131462 A1: grippers
  # "anchor into the tube ends"; Seo et al., KAERI, IJARS 2016, doi 10.5772/62248: a robot
  # "hanging down from the tube sheets"). Where, in the plenum: ESTIMATE (chosen so that the
  # arm reaches manway and nozzle; docs/plants.md, The mount).
  base_xyz: [0.4, -0.1, -0.2]         # base origin = the carriage's centre at platform 0
  base_rpy: [3.14159265, 0.0, -0.07]  # base z (platform and joint 1 axis) pointing down
  home: [0.0, 0.94, 1.38, -1.25, -1.46, -1.07, -1.82, 1.25]
  mount:                              # in the base frame (z down); ESTIMATE sizes
    boxes:
      anchor: {size: [0.30, 0.30, 0.06], xyz: [0.0, 0.0, -0.17]}   # on the tube sheet face
      mast: {size: [0.08, 0.08, 0.74], xyz: [0.0, 0.0, 0.23]}      # anchor to full stroke
    riders: [carriage, link1]         # the carriage runs on the mast, link 1 turns about it
    anchor: [0.0, 0.0, -0.2]          # the anchor's face on the tube sheet (base frame, m)
    anchor_moment: 1250.0             # N m the tube-end grippers bear: ESTIMATE (no public
                                      # rating): the largest moment of the arm holding the
                                      # 26 kg centre segment, 985 N m over 20,000 random
                                      # configurations, times 1.25 (docs/robot.md, Loads)

geometry:
  bowl:
    inner_radius: 1.65        # ESTIMATE 1.52 to 1.70 m: inside diameter of the lower shell,
                              # 10 to 11.5 ft; no public figure found for the channel head
    wall_thickness: 0.10      # the modelled panels' thickness, not the real shell's

  tube_sheet:
    thickness: 0.54           # ESTIMATE 0.53 to 0.56 m (21 to 22 in); a public lower bound:
                              # more than 17 in (Catawba 2, LTR-CDME-06-17-NP, ML060670436)
    tube_end_layer: 0.025     # ESTIMATE 0 to 25 mm: tube ends flush to 3 mm proud, plugs
                              # standing proud by up to about 25 mm (no public figure)

  divider_plate:
    thickness: 0.05           # ESTIMATE 38 to 64 mm (1.5 to 2.5 in)

  manway:
    bore_diameter: 0.406      # 16 in: CE's (NRC HRTD CE Technology Manual 2.3, ML11251A016:
                              # "2 x 16 in ID" primary manways); ESTIMATE for Westinghouse
    length: 0.35              # ESTIMATE 0.20 to 0.35 m: head wall and manway pad
    azimuth: -0.698           # ESTIMATE: -40 deg about z from +x
    elevation: -0.436         # ESTIMATE: 25 deg below the tube sheet (public range not found)
    wall_thickness: 0.30      # the modelled ring of wall around the bore

  nozzle:                     # the primary outlet nozzle: frusto-conical, then cylindrical
                              # (EP 0488639 A1, [0002]: "a frusto-conical portion and a
                              # cylindrical portion")
    bore_diameter: 0.787      # 31 in, the crossover leg's inside diameter (NRC HRTD Westinghouse
                              # Technology Systems Manual 3.2.3.1, ML11223A213: hot leg 29 in,
                              # cold leg 27.5 in, crossover 31 in); ESTIMATE: the nozzle's bore
                              # taken as its pipe's. The inlet plenum's is the 29 in hot leg's
    length: 0.70              # ESTIMATE 0.5 to 0.9 m, mouth to safe end
    azimuth: 0.349            # ESTIMATE: 20 deg about z from +x
    elevation: -0.785         # ESTIMATE: 45 deg below the tube sheet (40 to 50 deg)
    wall_thickness: 0.30
    cone:
      mouth_diameter: 1.10    # ESTIMATE 1.0 to 1.27 m (40 to 50 in) at the bowl
      length: 0.25            # ESTIMATE 0.20 to 0.38 m (8 to 15 in)
    ring:                     # the dam's seat in the cylindrical portion (EP 0488639 A1: dams
                              # "installed over an internal portion" of the nozzle)
      depth: 0.33             # ESTIMATE 0.30 to 0.65 m from the mouth: 0.08 m past the cone
      width: 0.025            # ESTIMATE: a 25 mm ledge the dam's seal bears on
      thickness: 0.02

  facet_tolerance: 0.003
