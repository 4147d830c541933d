# Paper §5: more muscle still (× 1.7): the added leg mass makes the kick slower than macho's.
extends: _soccer_kick.yaml
description: the soccer kick by the more macho body (leg muscle volume × 1.7)
changes:
  preset: more_macho
