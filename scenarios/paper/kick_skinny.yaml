# Paper §5: "The average cross sectional area of all muscles [of the legs] were set to
# 50 percent ... the size of the bones and the muscle attachment sites were unchanged."
extends: _soccer_kick.yaml
description: the soccer kick by the skinny body (leg muscle volume × 0.5)
changes:
  preset: skinny
