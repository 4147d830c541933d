# The OpenSim example marker set of subject01 (gait2354/gait2392 pipelines) onto a model
# carrying those markers (gait2392_subject01_simbody.osim).
format: ocp-motion-mapping
version: 1
name: opensim_subject01
kind: markers
description: >-
  Model marker = measured marker of the same name. Weights mirror OpenSim's IK task set for
  this marker set as far as it could be inferred: Sternum 1, acromia 0.5 and Top.Head 0.1 are
  the values of OpenSim's documented example; the pelvis markers (ASIS, sacrum), the heels and
  the toe tips at 10 are inferred from OpenSim's own result (subject01_walk1_ik.mot), whose
  residuals on exactly these markers are about a third of the others'. Every other marker has
  weight 1. The knee and ankle epicondyle/malleolus markers exist in the static trial only
  (optional). The scaling measurements follow OpenSim's ScaleTool practice of one or more
  marker pairs per segment, measured in the static trial.
up: +Y
markers:
  Sternum: 1
  R.Acromium: 0.5
  L.Acromium: 0.5
  Top.Head: 0.1
  R.ASIS: 10
  L.ASIS: 10
  V.Sacral: 10
  R.Thigh.Upper: 1
  R.Thigh.Front: 1
  R.Thigh.Rear: 1
  R.Knee.Lat: {weight: 1, optional: true}
  R.Knee.Med: {weight: 1, optional: true}
  R.Shank.Upper: 1
  R.Shank.Front: 1
  R.Shank.Rear: 1
  R.Ankle.Lat: {weight: 1, optional: true}
  R.Ankle.Med: {weight: 1, optional: true}
  R.Heel: 10
  R.Midfoot.Sup: 1
  R.Midfoot.Lat: 1
  R.Toe.Lat: 1
  R.Toe.Med: 1
  R.Toe.Tip: 10
  L.Thigh.Upper: 1
  L.Thigh.Front: 1
  L.Thigh.Rear: 1
  L.Knee.Lat: {weight: 1, optional: true}
  L.Knee.Med: {weight: 1, optional: true}
  L.Shank.Upper: 1
  L.Shank.Front: 1
  L.Shank.Rear: 1
  L.Ankle.Lat: {weight: 1, optional: true}
  L.Ankle.Med: {weight: 1, optional: true}
  L.Heel: 10
  L.Midfoot.Sup: 1
  L.Midfoot.Lat: 1
  L.Toe.Lat: 1
  L.Toe.Med: 1
  L.Toe.Tip: 10
scaling:
  - {name: pelvis, bodies: [pelvis], pairs: [[R.ASIS, L.ASIS], [R.ASIS, V.Sacral], [L.ASIS, V.Sacral]]}
  - {name: thigh_r, bodies: [femur_r], pairs: [[R.ASIS, R.Knee.Lat], [R.Thigh.Upper, R.Knee.Lat]]}
  - {name: shank_r, bodies: [tibia_r], pairs: [[R.Knee.Lat, R.Ankle.Lat], [R.Knee.Med, R.Ankle.Med]]}
  - {name: foot_r, bodies: [talus_r, calcn_r, toes_r], pairs: [[R.Heel, R.Toe.Tip]]}
  - {name: thigh_l, bodies: [femur_l], pairs: [[L.ASIS, L.Knee.Lat], [L.Thigh.Upper, L.Knee.Lat]]}
  - {name: shank_l, bodies: [tibia_l], pairs: [[L.Knee.Lat, L.Ankle.Lat], [L.Knee.Med, L.Ankle.Med]]}
  - {name: foot_l, bodies: [talus_l, calcn_l, toes_l], pairs: [[L.Heel, L.Toe.Tip]]}
  - {name: torso, bodies: [torso], pairs: [[Sternum, Top.Head], [R.Acromium, L.Acromium]]}
