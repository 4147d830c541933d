# CMU Graphics Lab motion-capture skeletons (Acclaim ASF/AMC) onto gait2392-based models.
format: ocp-motion-mapping
version: 1
name: cmu_asf
kind: skeleton
description: >-
  CMU ASF bones onto the gait2392 bodies. A bone's joint centre is where the bone starts:
  lfemur starts at the hip, ltibia at the knee, lfoot at the ankle, ltoes at the toe joint.
  The root is where lowerback starts, the skeleton's lumbar joint: it maps onto the model's
  lumbar joint (back). Spine, neck, shoulder and head points map onto torso points whose
  locations are first guesses re-estimated from the data (register); ltoes.end is the tip of
  the toes.
up: +Y
targets:
  - {source: lfemur, model: {joint: hip_l}}
  - {source: ltibia, model: {joint: knee_l}}
  - {source: lfoot, model: {joint: ankle_l}}
  - {source: ltoes, model: {joint: mtp_l}}
  - {source: ltoes.end, model: {body: toes_l, point: [0.05, -0.005, 0.0]}, weight: 0.5, register: true, optional: true}
  - {source: rfemur, model: {joint: hip_r}}
  - {source: rtibia, model: {joint: knee_r}}
  - {source: rfoot, model: {joint: ankle_r}}
  - {source: rtoes, model: {joint: mtp_r}}
  - {source: rtoes.end, model: {body: toes_r, point: [0.05, -0.005, 0.0]}, weight: 0.5, register: true, optional: true}
  - {source: root, model: {joint: back}}
  - {source: upperback, model: {body: torso, point: [-0.01, 0.12, 0.0]}, weight: 0.5, register: true}
  - {source: thorax, model: {body: torso, point: [-0.02, 0.25, 0.0]}, weight: 0.5, register: true}
  - {source: lowerneck, model: {body: torso, point: [-0.06, 0.42, 0.0]}, weight: 0.5, register: true}
  - {source: lhumerus, model: {body: torso, point: [0.003, 0.3715, -0.17]}, weight: 0.5, register: true}
  - {source: rhumerus, model: {body: torso, point: [0.003, 0.3715, 0.17]}, weight: 0.5, register: true}
  - {source: head, model: {body: torso, point: [-0.02, 0.55, 0.0]}, weight: 0.1, register: true}
scaling:
  # hip width sizes the pelvis sideways, the hips-to-lumbar distance up and forward
  - {name: pelvis_width, bodies: [pelvis], axes: z, pairs: [[lfemur, rfemur]]}
  - {name: pelvis_height, bodies: [pelvis], axes: xy, pairs: [[lfemur, root], [rfemur, root]]}
  - {name: thigh_l, bodies: [femur_l], pairs: [[lfemur, ltibia]]}
  - {name: shank_l, bodies: [tibia_l], pairs: [[ltibia, lfoot]]}
  - {name: foot_l, bodies: [talus_l, calcn_l, toes_l], pairs: [[lfoot, ltoes]]}
  - {name: thigh_r, bodies: [femur_r], pairs: [[rfemur, rtibia]]}
  - {name: shank_r, bodies: [tibia_r], pairs: [[rtibia, rfoot]]}
  - {name: foot_r, bodies: [talus_r, calcn_r, toes_r], pairs: [[rfoot, rtoes]]}
  - {name: torso, bodies: [torso], pairs: [[root, lowerneck], [lhumerus, rhumerus]]}
segments:
  pelvis: root
  femur_l: lfemur
  tibia_l: ltibia
  calcn_l: lfoot
  toes_l: ltoes
  femur_r: rfemur
  tibia_r: rtibia
  calcn_r: rfoot
  toes_r: rtoes
  torso: lowerback
