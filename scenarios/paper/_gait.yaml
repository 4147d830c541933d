# Shared by the gait_* scenarios.  Paper §5: "The footprints are set as constraints in
# these examples."  Two cycles of the built-in walk, so that both feet strike after the
# start and both sides' step lengths are measured (one cycle has a right strike only at its
# start).  The footprints are constraints whose place on the ground is free
# (`footprints: free`): each foot stays still on the ground while in contact, where the
# body puts it, so a changed body may change its steps (docs/scenarios.md, "The limp").
description: the built-in walk (two cycles) on the default body
model: default
motion: walk-two-cycles
options:
  contact:
    footprints: free
outputs:
  figures: report            # strobe, animation, plots and report.html in figures/ (docs/pictures.md)
