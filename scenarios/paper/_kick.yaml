# Shared by kick_child, kick_giant and kick_ipopt_vs_bfgs (a file starting with '_' is a base,
# not an experiment); the body comparisons (kick_default, kick_skinny, kick_macho,
# kick_more_macho) use the demanding soccer kick of _soccer_kick.yaml.
description: the built-in front kick on the default body
model: default
motion: front-kick
outputs:
  figures: report            # strobe, animation, plots and report.html in figures/ (docs/pictures.md)
  effector: toe_tip_r        # the kicking toe: its peak height and speed are the task metrics
