# The paper's two-pass protocol (§6) on the Bandai kick, one kick (1–3 s of the clip): the
# capture is first converted on the body the import sized (the baseline, computed once), then
# the right leg's muscles at 50 % and at 20 % of their maximum force convert that baseline.
# Measured in docs/real_captures.md ("Weakened legs on a real kick").
extends: _bandai_kick.yaml
description: the Bandai kick (1–3 s) with the right leg at 50 % and 20 % strength
motion:
  t0: 1.0
  t1: 3.0
  baseline: true
sweep:
  changes.muscles:
    - [{select: right_leg, scale: 0.5}]
    - [{select: right_leg, scale: 0.2}]
