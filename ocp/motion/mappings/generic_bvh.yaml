# BVH skeletons with the common joint names (MotionBuilder/HumanIK, Mixamo, the CMU BVH
# conversions) onto gait2392-based models.
format: ocp-motion-mapping
version: 1
name: generic_bvh
kind: skeleton
description: >-
  Common BVH naming: Hips, LeftUpLeg/RightUpLeg, LeftLeg, LeftFoot, LeftToeBase, Spine (or
  LowerBack), Spine1/Spine2/Chest, Neck, Head, LeftArm; Mixamo's "mixamorig:" names too.
  Each target lists the alternatives it accepts, first match wins. The lumbar joint is the
  first spinal joint above the hips; the Hips joint itself sits at different heights in
  different rigs, so its pelvis location is re-estimated from the data (register), as are the
  chest, neck, shoulder and head points on gait2392's rigid torso.
targets:
  - {source: [LeftUpLeg, LeftThigh, LeftHip, "mixamorig:LeftUpLeg"], model: {joint: hip_l}}
  - {source: [LeftLeg, LeftShin, LeftKnee, "mixamorig:LeftLeg"], model: {joint: knee_l}}
  - {source: [LeftFoot, LeftAnkle, "mixamorig:LeftFoot"], model: {joint: ankle_l}}
  - {source: [LeftToeBase, LeftToe, LeftToes, "mixamorig:LeftToeBase"], model: {joint: mtp_l}, optional: true}
  - {source: [RightUpLeg, RightThigh, RightHip, "mixamorig:RightUpLeg"], model: {joint: hip_r}}
  - {source: [RightLeg, RightShin, RightKnee, "mixamorig:RightLeg"], model: {joint: knee_r}}
  - {source: [RightFoot, RightAnkle, "mixamorig:RightFoot"], model: {joint: ankle_r}}
  - {source: [RightToeBase, RightToe, RightToes, "mixamorig:RightToeBase"], model: {joint: mtp_r}, optional: true}
  - {source: [Hips, Hip, Pelvis, "mixamorig:Hips"], model: {joint: [hip_r, hip_l]}, weight: 0.5, register: true}
  - {source: [LowerBack, Spine, Abdomen, "mixamorig:Spine"], model: {joint: back}}
  - {source: [Spine1, Chest, Spine2, "mixamorig:Spine1"], model: {body: torso, point: [-0.01, 0.12, 0.0]}, weight: 0.5, register: true, optional: true}
  - {source: [Neck, "mixamorig:Neck"], model: {body: torso, point: [-0.06, 0.42, 0.0]}, weight: 0.5, register: true}
  - {source: [LeftArm, LeftUpperArm, LeftShoulder, "mixamorig:LeftArm"], model: {body: torso, point: [0.003, 0.3715, -0.17]}, weight: 0.5, register: true, optional: true}
  - {source: [RightArm, RightUpperArm, RightShoulder, "mixamorig:RightArm"], model: {body: torso, point: [0.003, 0.3715, 0.17]}, weight: 0.5, register: true, optional: true}
  - {source: [Head, "mixamorig:Head"], model: {body: torso, point: [-0.02, 0.5, 0.0]}, weight: 0.1, register: true, optional: true}
scaling:
  # hip width sizes the pelvis sideways, the hips-to-lumbar distance up and forward
  - {name: pelvis_width, bodies: [pelvis], axes: z, pairs: [[LeftUpLeg, RightUpLeg]]}
  - {name: pelvis_height, bodies: [pelvis], axes: xy, pairs: [[LeftUpLeg, Spine], [RightUpLeg, Spine]]}
  - {name: thigh_l, bodies: [femur_l], pairs: [[LeftUpLeg, LeftLeg]]}
  - {name: shank_l, bodies: [tibia_l], pairs: [[LeftLeg, LeftFoot]]}
  - {name: foot_l, bodies: [talus_l, calcn_l, toes_l], pairs: [[LeftFoot, LeftToeBase]]}
  - {name: thigh_r, bodies: [femur_r], pairs: [[RightUpLeg, RightLeg]]}
  - {name: shank_r, bodies: [tibia_r], pairs: [[RightLeg, RightFoot]]}
  - {name: foot_r, bodies: [talus_r, calcn_r, toes_r], pairs: [[RightFoot, RightToeBase]]}
  - {name: torso, bodies: [torso], pairs: [[Spine, Neck], [LeftArm, RightArm]]}
segments:
  pelvis: [Hips, Hip, Pelvis, "mixamorig:Hips"]
  femur_l: [LeftUpLeg, LeftThigh, LeftHip, "mixamorig:LeftUpLeg"]
  tibia_l: [LeftLeg, LeftShin, LeftKnee, "mixamorig:LeftLeg"]
  calcn_l: [LeftFoot, LeftAnkle, "mixamorig:LeftFoot"]
  toes_l: [LeftToeBase, LeftToe, LeftToes, "mixamorig:LeftToeBase"]
  femur_r: [RightUpLeg, RightThigh, RightHip, "mixamorig:RightUpLeg"]
  tibia_r: [RightLeg, RightShin, RightKnee, "mixamorig:RightLeg"]
  calcn_r: [RightFoot, RightAnkle, "mixamorig:RightFoot"]
  toes_r: [RightToeBase, RightToe, RightToes, "mixamorig:RightToeBase"]
  torso: [LowerBack, Spine, Abdomen, "mixamorig:Spine"]
