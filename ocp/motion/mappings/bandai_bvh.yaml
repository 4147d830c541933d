# Bandai-Namco Research Motion Dataset skeleton (22 joints, 6 channels each, cm)
# onto gait2392-based models such as ocp's default model.
format: ocp-motion-mapping
version: 1
name: bandai_bvh
kind: skeleton
description: >-
  The Bandai-Namco Research Motiondataset skeleton (joint_Root, Hips, Spine, Chest, Neck,
  Head, Shoulder/UpperArm/LowerArm/Hand and UpperLeg/LowerLeg/Foot/Toes per side) onto the
  gait2392 bodies. Joint centres that have a model counterpart (hips, knees, ankles, the
  lumbar joint) map onto that joint's centre; the Toes joint onto a calcaneus point that keeps
  the foot's inclination (see below); the chest, neck, shoulders and head have
  none in gait2392's rigid torso, so they map onto torso points whose locations are first
  guesses (from the Rajagopal 2016 torso) re-estimated from the data (register). Writing a
  converted motion back onto the source drives Hips (rotation and translation), Spine and
  UpperLeg/LowerLeg/Foot/Toes; joint_Root, Chest, Neck, Head, Shoulder, UpperArm, LowerArm
  and Hand have no model body and keep their original channels.
up: +Y
targets:
  - {source: UpperLeg_L, model: {joint: hip_l}}
  - {source: LowerLeg_L, model: {joint: knee_l}}
  - {source: Foot_L, model: {joint: ankle_l}}
  # The skeleton's foot bone runs from a high ankle (11.7 cm above the floor in stance) down
  # to the Toes joint (4.2 cm): 39.6 deg below the sole in both clips' stance phases, against
  # 18.6 deg for gait2392's ankle-to-MTP line. Mapping Toes onto the MTP centre would bend
  # every flat foot 21 deg toes-down, so the toes target is the calcaneus point at the
  # ankle-to-MTP distance (0.1377 m) on a 39.6 deg line from the ankle: a flat foot stays flat.
  - {source: Toes_L, model: {body: calcn_l, point: [0.1549, -0.0458, 0.0]}}
  - {source: UpperLeg_R, model: {joint: hip_r}}
  - {source: LowerLeg_R, model: {joint: knee_r}}
  - {source: Foot_R, model: {joint: ankle_r}}
  - {source: Toes_R, model: {body: calcn_r, point: [0.1549, -0.0458, 0.0]}}
  # Spine is the skeleton's lowest spinal joint: the lumbar joint centre of the model.
  - {source: Spine, model: {joint: back}}
  - {source: Chest, model: {body: torso, point: [-0.01, 0.1, 0.0]}, weight: 0.5, register: true}
  - {source: Neck, model: {body: torso, point: [-0.06, 0.42, 0.0]}, weight: 0.5, register: true}
  - {source: UpperArm_L, model: {body: torso, point: [0.003, 0.3715, -0.17]}, weight: 0.5, register: true}
  - {source: UpperArm_R, model: {body: torso, point: [0.003, 0.3715, 0.17]}, weight: 0.5, register: true}
  - {source: Head, model: {body: torso, point: [-0.02, 0.5, 0.0]}, weight: 0.1, register: true}
scaling:
  # hip width sizes the pelvis sideways, the hips-to-lumbar distance up and forward
  - {name: pelvis_width, bodies: [pelvis], axes: z, pairs: [[UpperLeg_L, UpperLeg_R]]}
  - {name: pelvis_height, bodies: [pelvis], axes: xy, pairs: [[UpperLeg_L, Spine], [UpperLeg_R, Spine]]}
  - {name: thigh_l, bodies: [femur_l], pairs: [[UpperLeg_L, LowerLeg_L]]}
  - {name: shank_l, bodies: [tibia_l], pairs: [[LowerLeg_L, Foot_L]]}
  - {name: foot_l, bodies: [talus_l, calcn_l, toes_l], pairs: [[Foot_L, Toes_L]]}
  - {name: thigh_r, bodies: [femur_r], pairs: [[UpperLeg_R, LowerLeg_R]]}
  - {name: shank_r, bodies: [tibia_r], pairs: [[LowerLeg_R, Foot_R]]}
  - {name: foot_r, bodies: [talus_r, calcn_r, toes_r], pairs: [[Foot_R, Toes_R]]}
  - {name: torso, bodies: [torso], pairs: [[Spine, Neck], [UpperArm_L, UpperArm_R]]}
segments:
  pelvis: Hips
  femur_l: UpperLeg_L
  tibia_l: LowerLeg_L
  calcn_l: Foot_L
  toes_l: Toes_L
  femur_r: UpperLeg_R
  tibia_r: LowerLeg_R
  calcn_r: Foot_R
  toes_r: Toes_R
  torso: Spine
