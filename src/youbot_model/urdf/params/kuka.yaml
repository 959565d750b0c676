# youBot parameters, params:=kuka.  SI units: m, rad, kg, kg*m^2, N*m, N*m*s/rad.
# Every number below is taken from tests/data/youbot_kuka_params.json, which records
# the published values of mas-group/youbot_description (GPLv3; only the numbers are used, no file
# of it is copied) and of the KUKA youBot manual.  tests/test_model.py checks them against that file.
name: kuka
about: "KUKA youBot, youbot_description published numbers"

# Arm mount: arm_link_0 relative to base_link (source: robots/youbot.urdf.xacro).
arm_mount: {xyz: [0.143, 0.0, 0.046], rpy: [0.0, 0.0, 0.0]}

# Joint origins, axes, limits, efforts, velocities (source: urdf/youbot_arm/arm.urdf.xacro and
# limits.urdf.xacro).  damping [N*m*s/rad] and friction [N*m] from the same files' <dynamics>.
joints:
  arm_joint_1: {parent: arm_link_0, child: arm_link_1, xyz: [0.024, 0.0, 0.096], rpy: [0.0, 0.0, 2.9670597283903604],
                axis: [0, 0, -1], lower: 0.0, upper: 5.8992128, effort: 9.5, velocity: 1.5707963, damping: 1.0, friction: 0.5}
  arm_joint_2: {parent: arm_link_1, child: arm_link_2, xyz: [0.033, 0.0, 0.019], rpy: [0.0, -1.1344640137963142, 0.0],
                axis: [0, 1, 0], lower: 0.0, upper: 2.7052603, effort: 9.5, velocity: 1.5707963, damping: 1.0, friction: 0.5}
  arm_joint_3: {parent: arm_link_2, child: arm_link_3, xyz: [0.0, 0.0, 0.155], rpy: [0.0, 2.548180707911721, 0.0],
                axis: [0, 1, 0], lower: -5.1836279, upper: 0.0, effort: 6.0, velocity: 1.5707963, damping: 1.0, friction: 0.5}
  arm_joint_4: {parent: arm_link_3, child: arm_link_4, xyz: [0.0, 0.0, 0.135], rpy: [0.0, -1.7889624832941877, 0.0],
                axis: [0, 1, 0], lower: 0.0, upper: 3.5779249, effort: 2.0, velocity: 1.5707963, damping: 1.0, friction: 0.5}
  arm_joint_5: {parent: arm_link_4, child: arm_link_5, xyz: [-0.002, 0.0, 0.13], rpy: [0.0, 0.0, 2.923426497090502],
                axis: [0, 0, -1], lower: 0.0, upper: 5.8468529, effort: 1.0, velocity: 1.5707963, damping: 0.5, friction: 0.5}

# Link inertials: mass [kg], centre of mass [m] in the link frame, inertia [kg*m^2] about the centre
# of mass, axes parallel to the link frame, as [ixx, ixy, ixz, iyy, iyz, izz]
# (source: youbot_description arm.urdf.xacro; arm_link_0's inertia is a placeholder there).
links:
  arm_link_0: {mass: 0.961, com: [0.0, 0.0, 0.0], inertia: [0.01, 0.0, 0.0, 0.01, 0.0, 0.01]}
  arm_link_1: {mass: 1.39,  com: [0.01489, 0.00213, 0.00213],  inertia: [0.0029525, 0.0, 0.0, 0.0060091, 0.0, 0.0058821]}
  arm_link_2: {mass: 1.318, com: [0.01053, -0.0307, 0.08597],  inertia: [0.0031145, 0.0, 0.0, 0.0005843, 0.0, 0.0031631]}
  arm_link_3: {mass: 0.821, com: [0.0001, 0.0207, 0.07107],    inertia: [0.00172767, 0.0, 0.0, 0.00041967, 0.0, 0.0018468]}
  arm_link_4: {mass: 0.769, com: [0.00011, -0.02, 0.05019],    inertia: [0.0006764, 0.0, 0.0, 0.0010573, 0.0, 0.000661]}
  arm_link_5: {mass: 0.687, com: [0.0, 0.00115, -0.01683],     inertia: [0.0001934, 0.0, 0.0, 0.0001602, 0.0, 0.0000689]}

# Gripper (source: urdf/youbot_gripper/*.xacro): palm fixed on arm_link_5, two prismatic fingers.
# The source gives the masses only; the inertias here are those of the solid boxes drawn for the
# palm (0.06 x 0.10 x 0.046 m) and each finger (0.02 x 0.01 x 0.028 m) -- our own estimate.
gripper:
  palm: {xyz: [0.0, 0.0, 0.0], rpy: [0.0, 0.0, 0.0], mass: 0.1, com: [0.0, 0.0, 0.023],
         size: [0.06, 0.10, 0.046]}
  finger: {mass: 0.01, size: [0.02, 0.01, 0.028]}
  finger_joints:
    gripper_finger_joint_l: {xyz: [0.004, 0.008, 0.046], rpy: [0.0, 0.0, 3.141592653589793], axis: [0, -1, 0],
                             lower: 0.0, upper: 0.0115, effort: 1.0, velocity: 0.1}
    gripper_finger_joint_r: {xyz: [0.004, -0.008, 0.046], rpy: [0.0, 0.0, 0.0], axis: [0, 1, 0],
                             lower: 0.0, upper: 0.0115, effort: 1.0, velocity: 0.1}
  # Tool frame: the grasp centre on the wrist-roll axis, half-way along the 28 mm finger pads
  # (our own choice; the source has no tool frame).
  tip_xyz: [0.0, 0.0, 0.060]

# Mobile base (source: urdf/youbot_base/base.urdf.xacro): base_link box, four wheels (not actuated
# in this model: the base moves through the base_x / base_y / base_yaw joints) and the plate.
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
