# wbc robot description of PAL Robotics' TIAGo (the URDF that example-robot-data ships).
# Proves the robot description is data, not code: nothing in wbc is Fetch-specific.
name: tiago
urdf: {distribution: example-robot-data, path: robots/tiago_description/robots/tiago.urdf}
root_link: base_footprint

base:
  type: diff_drive
  wheels: {right: wheel_right_joint, left: wheel_left_joint}
  wheel_radius: 0.0985          # [m] wheel collision cylinder in the URDF
  wheel_separation: 0.4044      # [m] wheel joints at y = +-0.2022
  footprint_radius: 0.30        # [m]
  limits:
    v_max: 1.0                  # [m/s]
    a_max: 1.0                  # [m/s^2]
    omega_max: 1.0              # [rad/s]
    alpha_max: 2.0              # [rad/s^2]
    wheel_speed_max: 10.152284264   # [rad/s] the URDF's wheel velocity limit

groups:
  torso: [torso_lift_joint]
  arm: [arm_1_joint, arm_2_joint, arm_3_joint, arm_4_joint, arm_5_joint, arm_6_joint, arm_7_joint]
  head: [head_1_joint, head_2_joint]

arm_base: torso_lift_link
end_effector: arm_tool_link

poses:
  home:
    torso_lift_joint: 0.15
    arm_1_joint: 0.2
    arm_2_joint: -1.34
    arm_3_joint: -0.2
    arm_4_joint: 1.94
    arm_5_joint: -1.57
    arm_6_joint: 1.37
    arm_7_joint: 0.0

gains:
  computed_torque: {kp: 400.0, kd: 40.0}
  base: {kx: 3.0, ky: 30.0, ktheta: 6.0}
  wheel_velocity: {kp: 8.0, ki: 20.0}
