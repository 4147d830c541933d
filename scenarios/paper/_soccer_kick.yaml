# Shared by kick_default, kick_skinny, kick_macho, kick_more_macho (a file starting with '_' is
# a base, not an experiment): the built-in soccer kick, a real capture (CMU 10_01) made feasible
# on the default body once — the paper's §6 protocol; each body converts that baseline again.
# Demanding (right toe 0.40 m high at 9.2 m/s, hip flexion 49°), so a weaker body kicks lower.
description: the built-in soccer kick (CMU 10_01, the default body's feasible baseline)
model: default
motion: soccer-kick
outputs:
  figures: report            # strobe, animation, plots and report.html in figures/ (docs/pictures.md)
  effector: toe_tip_r        # the kicking toe: its peak height and speed are the task metrics
options:
  contact:
    # The baseline was made with its phases held by the footprint penalty (a capture's phases
    # are), and every body converts it on that same problem.  (Pinned as hard rows once per
    # span, with footprints on the plane, IPOPT found the problem infeasible: 90 iterations.)
    footprints: penalty
