# Paper §5: "the volume of the muscles of the legs were 1.4 times increased".
extends: _soccer_kick.yaml
description: the soccer kick by the macho body (leg muscle volume × 1.4)
changes:
  preset: macho
