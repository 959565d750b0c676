# youBot parameters, params:=thesis: the thesis' own estimates (Chapter 3), in SI.
# The thesis gives millimetres and kg*mm^2; they are converted here, once (1 mm = 1e-3 m,
# 1 kg*mm^2 = 1e-6 kg*m^2).  Numbers are those of tests/data/thesis_tables.json.
#
# Frame: base_link is the thesis' "mobile platform frame" (x fore, y left, z up, origin at the base
# centre).  At the candle pose every arm link frame is parallel to it ("manipulator zero position
# aligns all inertial frames parallel to the base"), so the thesis' platform-frame numbers become
# link-frame numbers by subtracting the link origin.
#
# What the thesis does NOT give is taken from the KUKA set (params/kuka.yaml) and marked [kuka]:
# link masses ("masses: not given by the thesis"), joint limits, efforts, velocities, damping,
# friction, the axial offsets of the two vertical joints (Table 3-1 leaves their z open), the
# gripper and the base.
name: thesis
about: "KUKA youBot, thesis Tables 3-1..3-3 (masses and limits from the KUKA data)"

# Table 3-1: arm joint 1 is 160 mm fore of the platform centre; joint 2's axis is at x = 193 mm,
# z = 267 mm.  Joint 1 -> joint 2 is (33, 0, 19) mm [kuka], so joint 1 sits at z = 248 mm and
# arm_link_0 (96 mm below joint 1 [kuka]) at (136, 0, 152) mm.
arm_mount: {xyz: [0.136, 0.0, 0.152], rpy: [0.0, 0.0, 0.0]}

# Origins from Table 3-1 (joint 3 at z = 422 mm, joint 4 at 557 mm, joint 5 on x = 193 mm).
# Joint 1's origin yaw is 169 deg (the driver's candle angle), not the kuka set's 170 deg, so that at
# the candle pose the arm faces exactly along the platform's x axis and Table 3-1 is reproduced
# (see the note on candle_pose in youbot_kuka_params.json).  Joint 5's axial offset, 130 mm, is [kuka].
joints:
  arm_joint_1: {parent: arm_link_0, child: arm_link_1, xyz: [0.024, 0.0, 0.096], rpy: [0.0, 0.0, 2.949606435870417],
                axis: [0, 0, -1], lower: 0.0, upper: 5.8992128, effort: 9.5, velocity: 1.5707963, damping: 1.0, friction: 0.5}
  arm_joint_2: {parent: arm_link_1, child: arm_link_2, xyz: [0.033, 0.0, 0.019], rpy: [0.0, -1.1344640137963142, 0.0],
                axis: [0, 1, 0], lower: 0.0, upper: 2.7052603, effort: 9.5, velocity: 1.5707963, damping: 1.0, friction: 0.5}
  arm_joint_3: {parent: arm_link_2, child: arm_link_3, xyz: [0.0, 0.0, 0.155], rpy: [0.0, 2.548180707911721, 0.0],
                axis: [0, 1, 0], lower: -5.1836279, upper: 0.0, effort: 6.0, velocity: 1.5707963, damping: 1.0, friction: 0.5}
  arm_joint_4: {parent: arm_link_3, child: arm_link_4, xyz: [0.0, 0.0, 0.135], rpy: [0.0, -1.7889624832941877, 0.0],
                axis: [0, 1, 0], lower: 0.0, upper: 3.5779249, effort: 2.0, velocity: 1.5707963, damping: 1.0, friction: 0.5}
  arm_joint_5: {parent: arm_link_4, child: arm_link_5, xyz: [0.0, 0.0, 0.13], rpy: [0.0, 0.0, 2.923426497090502],
                axis: [0, 0, -1], lower: 0.0, upper: 5.8468529, effort: 1.0, velocity: 1.5707963, damping: 0.5, friction: 0.5}

# Centres of mass: Table 3-2 (platform frame, mm) minus the link origin at the candle pose:
#   link 1 (160, 10, 300) - (160, 0, 248) ;  link 2 (193, -30, 395) - (193, 0, 267)
#   link 3 (193, 20, 540) - (193, 0, 422) ;  link 4 (193, -12, 645) - (193, 0, 557)
#   link 5 (193, 0, 730)  - (193, 0, 687)
# Inertias: Table 3-3, principal moments [longitudinal x, lateral y, vertical z] in kg*mm^2 -> kg*m^2.
# Masses [kuka].  arm_link_0 is not torque controlled and the thesis does not model it [kuka].
links:
  arm_link_0: {mass: 0.961, com: [0.0, 0.0, 0.0], inertia: [0.01, 0.0, 0.0, 0.01, 0.0, 0.01]}
  arm_link_1: {mass: 1.39,  com: [0.0, 0.010, 0.052],  inertia: [0.0062, 0.0, 0.0, 0.0064, 0.0, 0.0039]}
  arm_link_2: {mass: 1.318, com: [0.0, -0.030, 0.128], inertia: [0.0044, 0.0, 0.0, 0.0044, 0.0, 0.00082]}
  arm_link_3: {mass: 0.821, com: [0.0, 0.020, 0.118],  inertia: [0.0026, 0.0, 0.0, 0.0025, 0.0, 0.00054]}
  arm_link_4: {mass: 0.769, com: [0.0, -0.012, 0.088], inertia: [0.0012, 0.0, 0.0, 0.0011, 0.0, 0.00087]}
  arm_link_5: {mass: 0.687, com: [0.0, 0.0, 0.043],    inertia: [0.00034, 0.0, 0.0, 0.00028, 0.0, 0.00016]}

# Gripper [kuka], with the fingers centred on the wrist-roll axis (x offset 0 instead of 4 mm) so that
# the thesis' claim of no gravity torque on the wrist roll holds with the gripper mounted.
# The tool frame is the thesis' g_st(0): 724 mm above the platform centre on x = 193 mm
# (Appendix A), i.e. 37 mm above arm_link_5.
gripper:
  palm: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0], mass: 0.1, com: [0.0, 0.0, 0.023],
         size: [0.06, 0.10, 0.046]}
  finger: {mass: 0.01, size: [0.02, 0.01, 0.028]}
  finger_joints:
    gripper_finger_joint_l: {xyz: [0.0, 0.008, 0.046], rpy: [0.0, 0.0, 3.141592653589793], axis: [0, -1, 0],
                             lower: 0.0, upper: 0.0115, effort: 1.0, velocity: 0.1}
    gripper_finger_joint_r: {xyz: [0.0, -0.008, 0.046], rpy: [0.0, 0.0, 0.0], axis: [0, 1, 0],
                             lower: 0.0, upper: 0.0115, effort: 1.0, velocity: 0.1}
  tip_xyz: [0.0, 0.0, 0.037]

# Base [kuka].
base:
  mass: 22.0
  com: [0.0, 0.0, 0.0]
  inertia: [5.652232699207, -0.009719934438, 1.293988226423, 5.669473158652, -0.007379583694, 3.683196351726]
  box_size: [0.57, 0.36, 0.1]
  wheel_radius: 0.0475
  wheel_width: 0.045
  wheel_mass: 1.4
  caster_offsets: [0.228, 0.158, -0.034]
  plate: {mass: 2.397, xyz: [-0.159, 0.0, 0.046], size: [0.24, 0.34, 0.012]}
