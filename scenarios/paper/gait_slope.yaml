# Paper §5, Figure 9(c): "a gait motion walking up a slope was created by changing the
# direction of the gravity ... The slope is 30 degrees."  One cycle of the walk, with its
# footprints held where the walk put them: the claim needs no step lengths, and on two
# cycles the 30° slope bent the trunk through 64° (tracking 11° RMS, against 4.5° here).
extends: _gait.yaml
description: the walk up a 30° slope (gravity turned), footprints held
motion: walk
changes:
  preset: slope
options:
  contact:
    footprints: fixed
