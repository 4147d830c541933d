# The reference for the body comparisons: the soccer kick by the default body, unchanged.
extends: _soccer_kick.yaml
description: "the built-in soccer kick by the default body (the reference for skinny, macho, more macho)"
