# Paper §5, Figure 9(c): "a gait motion walking up a slope was created by changing the
# direction of the gravity ... The slope is 30 degrees."
extends: _gait.yaml
description: the walk up a 30° slope (gravity turned), footprints held where the walk put them
changes:
  preset: slope
options:
  contact:
    footprints: fixed
