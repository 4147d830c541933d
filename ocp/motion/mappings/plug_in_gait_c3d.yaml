# Vicon Plug-in-Gait-like lower-body marker sets in C3D files (the OpenSim test trial
# walking2.c3d is the reference: RASI/LASI/RPSI/LPSI, thigh and shank clusters RTH1-3/RTB1-3,
# femoral condyles RLFC/RMFC, malleoli RLMAL/RMMAL, heel RCAL, metatarsals RMT1/RMT2, trunk
# C7/T10/CLAV/STRN, head R/LFHD R/LBHD, and the hip, knee and ankle joint centres RHJC/RKJC/RAJC
# that Vicon's model computes) onto gait2392-based models (the default model has no markers).
#
# What the entries mean:
#  * R/L HJC, KJC, AJC -> the hip, knee and ankle joint centres of the model (the origins of
#    femur, tibia and talus); they carry the most weight and are what sizes the legs.
#  * R/L ASI, PSI -> points on the pelvis (rough first guesses on gait2392's pelvis, after the
#    subject01 ASIS / V.Sacral and Rajagopal2016 RPSI markers), re-estimated from the data
#    (register).  All other body points below are first guesses re-estimated the same way.
#  * R/L LFC, MFC (lateral/medial femoral condyles) -> femur points either side of the knee
#    centre; R/L LMAL, MMAL (malleoli) -> tibia points either side of the ankle centre: they set
#    the knee and ankle axes, so the hip rotation is defined with a straight knee.  In Vicon
#    output they are often virtual (rigid with the joint centres); registered.
#  * R/L CAL (heel), MT1 (medial, first metatarsal), MT2 (lateral) -> calcaneus points (foot
#    orientation: ankle and subtalar angles), registered.
#  * C7, T10, CLAV, STRN -> torso points (lumbar angles), registered, low weight.
#  Thigh/shank cluster markers (soft tissue) and head markers (gait2392's head is rigid with the
#  torso) are not used.
#
# Sizing: leg segment lengths from joint-centre distances (hip-knee, knee-ankle), pelvis width
# from the hip-centre distance.  Marker data are sized from a static trial only (--static); for
# these computed joint centres, whose distances are rigid, the walking trial itself can serve as
# the static trial (the measurements are medians over its frames).
# e.g. ocp motion import walking2.c3d --model default --mapping plug_in_gait_c3d
#        --static walking2.c3d --t0 2 --t1 3 -o walk.mot
# Lab frame: Vicon is Z up (up: +Z below); the heading (walking direction) is free, found by
# the IK's search over the root rotation.  mtp angles are locked: no toe marker.
format: ocp-motion-mapping
version: 1
name: plug_in_gait_c3d
kind: markers
description: >-
  Vicon Plug-in-Gait-like lower body (walking2.c3d): computed hip/knee/ankle joint centres onto
  the model's joint centres (weight 10), pelvis ASIS/PSIS (5), femoral condyles and malleoli (1),
  heel and metatarsal markers (5) and trunk markers (0.5) onto registered body points. Segment
  lengths from joint-centre distances.
up: +Z
targets:
  # joint centres
  - {source: RHJC, model: {joint: hip_r}, weight: 10}
  - {source: RKJC, model: {joint: knee_r}, weight: 10}
  - {source: RAJC, model: {joint: ankle_r}, weight: 10}
  - {source: LHJC, model: {joint: hip_l}, weight: 10}
  - {source: LKJC, model: {joint: knee_l}, weight: 10}
  - {source: LAJC, model: {joint: ankle_l}, weight: 10}
  # pelvis
  - {source: RASI, model: {body: pelvis, point: [0.02, 0.02, 0.09]}, weight: 5, register: true}
  - {source: LASI, model: {body: pelvis, point: [0.02, 0.02, -0.09]}, weight: 5, register: true}
  - {source: RPSI, model: {body: pelvis, point: [-0.20, 0.06, 0.05]}, weight: 5, register: true}
  - {source: LPSI, model: {body: pelvis, point: [-0.20, 0.06, -0.05]}, weight: 5, register: true}
  # knee and ankle axes
  - {source: RLFC, model: {body: femur_r, point: [0.0, -0.40, 0.05]}, register: true, optional: true}
  - {source: RMFC, model: {body: femur_r, point: [0.0, -0.40, -0.05]}, register: true, optional: true}
  - {source: LLFC, model: {body: femur_l, point: [0.0, -0.40, -0.05]}, register: true, optional: true}
  - {source: LMFC, model: {body: femur_l, point: [0.0, -0.40, 0.05]}, register: true, optional: true}
  - {source: RLMAL, model: {body: tibia_r, point: [-0.005, -0.43, 0.045]}, register: true, optional: true}
  - {source: RMMAL, model: {body: tibia_r, point: [0.005, -0.43, -0.045]}, register: true, optional: true}
  - {source: LLMAL, model: {body: tibia_l, point: [-0.005, -0.43, -0.045]}, register: true, optional: true}
  - {source: LMMAL, model: {body: tibia_l, point: [0.005, -0.43, 0.045]}, register: true, optional: true}
  # feet
  - {source: RCAL, model: {body: calcn_r, point: [-0.01, 0.0, 0.0]}, weight: 5, register: true}
  - {source: RMT1, model: {body: calcn_r, point: [0.19, 0.0, -0.025]}, weight: 5, register: true}
  - {source: RMT2, model: {body: calcn_r, point: [0.18, 0.0, 0.055]}, weight: 5, register: true}
  - {source: LCAL, model: {body: calcn_l, point: [-0.01, 0.0, 0.0]}, weight: 5, register: true}
  - {source: LMT1, model: {body: calcn_l, point: [0.19, 0.0, 0.025]}, weight: 5, register: true}
  - {source: LMT2, model: {body: calcn_l, point: [0.18, 0.0, -0.055]}, weight: 5, register: true}
  # trunk
  - {source: C7, model: {body: torso, point: [-0.09, 0.42, 0.0]}, weight: 0.5, register: true, optional: true}
  - {source: T10, model: {body: torso, point: [-0.12, 0.18, 0.0]}, weight: 0.5, register: true, optional: true}
  - {source: CLAV, model: {body: torso, point: [0.03, 0.40, 0.0]}, weight: 0.5, register: true, optional: true}
  - {source: STRN, model: {body: torso, point: [0.08, 0.22, 0.0]}, weight: 0.5, register: true, optional: true}
scaling:
  - {name: pelvis_width, bodies: [pelvis], axes: z, pairs: [[RHJC, LHJC]]}
  - {name: thigh_r, bodies: [femur_r], pairs: [[RHJC, RKJC]]}
  - {name: shank_r, bodies: [tibia_r], pairs: [[RKJC, RAJC]]}
  - {name: thigh_l, bodies: [femur_l], pairs: [[LHJC, LKJC]]}
  - {name: shank_l, bodies: [tibia_l], pairs: [[LKJC, LAJC]]}
locked:
  mtp_angle_r: 0.0
  mtp_angle_l: 0.0
