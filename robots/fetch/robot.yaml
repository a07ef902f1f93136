# wbc robot description of Fetch: what a URDF cannot say.
# Sources of every number: robots/fetch/README.md.
name: fetch
urdf: fetch.urdf                # relative to this file
root_link: base_link            # the planar root joint (x, y, yaw) attaches the world to this link

base:
  type: diff_drive
  wheels: {right: r_wheel_joint, left: l_wheel_joint}
  wheel_radius: 0.0613          # [m]
  wheel_separation: 0.37476     # [m] track, wheel joints at y = +-0.18738
  footprint_radius: 0.30        # [m] disc that covers the base, for inflating occupancy grids
  limits:
    v_max: 1.0                  # [m/s]
    a_max: 0.75                 # [m/s^2]
    omega_max: 1.5              # [rad/s]
    alpha_max: 3.0              # [rad/s^2]
    wheel_speed_max: 17.4       # [rad/s]

groups:
  torso: [torso_lift_joint]
  arm: [shoulder_pan_joint, shoulder_lift_joint, upperarm_roll_joint, elbow_flex_joint,
        forearm_roll_joint, wrist_flex_joint, wrist_roll_joint]
  head: [head_pan_joint, head_tilt_joint]
  gripper: [r_gripper_finger_joint, l_gripper_finger_joint]

arm_base: torso_lift_link
end_effector: gripper_link

gripper:
  fingers: [r_gripper_finger_joint, l_gripper_finger_joint]
  max_effort: 60.0              # [N] per finger
  finger_pad_offset: 0.0        # [m] inner pad face at |y| = offset + q_finger in gripper_link

manipulation:                   # how this robot picks and places (wbc.task), lengths in [m]
  reach_distance: 0.72          # horizontal base_link -> object distance a pick's standoff aims for
  shoulder_above_object: 0.25   # torso lift puts the shoulder this far above the object
  p_base_stow: [0.55, 0.0, 0.60]  # carry position of the gripper in base_link (+ torso lift in z)
  pre_grasp_distance: 0.15      # back from the grasp along the approach axis
  lift_height: 0.05             # lift of a grasped object off its support
  retreat_distance: 0.15        # back out of a shelf after a pick
  place_retreat_distance: 0.20  # back away from a zone after a release

poses:                          # keyed by joint name; joints not named keep their neutral value
  home:
    torso_lift_joint: 0.0
    shoulder_pan_joint: 0.0
    shoulder_lift_joint: 0.0
    upperarm_roll_joint: 0.0
    elbow_flex_joint: 0.0
    forearm_roll_joint: 0.0
    wrist_flex_joint: 0.0
    wrist_roll_joint: 0.0
  tuck:
    torso_lift_joint: 0.05
    shoulder_pan_joint: 1.32
    shoulder_lift_joint: 1.40
    upperarm_roll_joint: -0.2
    elbow_flex_joint: 1.72
    forearm_roll_joint: 0.0
    wrist_flex_joint: 1.66
    wrist_roll_joint: 0.0
    r_gripper_finger_joint: 0.05
    l_gripper_finger_joint: 0.05
  ready:
    torso_lift_joint: 0.25
    shoulder_pan_joint: 0.0
    shoulder_lift_joint: -0.4
    upperarm_roll_joint: 0.0
    elbow_flex_joint: 1.6
    forearm_roll_joint: 0.0
    wrist_flex_joint: 0.4
    wrist_roll_joint: 0.0
    r_gripper_finger_joint: 0.05
    l_gripper_finger_joint: 0.05

gains:                          # default controller gains, keyed by joint name or group
  pid:                          # JointPID: tau = Kp e + Ki int(e) - Kd qdot_filtered (+ g(q))
    torso_lift_joint:    {kp: 20000.0, ki: 2000.0, kd: 2000.0}
    shoulder_pan_joint:  {kp: 800.0, ki: 100.0, kd: 60.0}
    shoulder_lift_joint: {kp: 1500.0, ki: 200.0, kd: 100.0}
    upperarm_roll_joint: {kp: 600.0, ki: 80.0, kd: 40.0}
    elbow_flex_joint:    {kp: 600.0, ki: 80.0, kd: 40.0}
    forearm_roll_joint:  {kp: 300.0, ki: 40.0, kd: 15.0}
    wrist_flex_joint:    {kp: 300.0, ki: 40.0, kd: 15.0}
    wrist_roll_joint:    {kp: 100.0, ki: 10.0, kd: 5.0}
    head_pan_joint:      {kp: 20.0, ki: 0.0, kd: 1.0}
    head_tilt_joint:     {kp: 20.0, ki: 0.0, kd: 1.0}
    r_gripper_finger_joint: {kp: 3000.0, ki: 0.0, kd: 100.0}
    l_gripper_finger_joint: {kp: 3000.0, ki: 0.0, kd: 100.0}
  computed_torque: {kp: 400.0, kd: 40.0, ki: 2000.0}  # [1/s^2], [1/s], [1/s^3]: kp, kd critically
                                # damped (omega_n = 20 rad/s); ki < kd kp removes model-error offsets
  base: {kx: 3.0, ky: 30.0, ktheta: 6.0}    # Kanayama tracking law gains
  wheel_velocity: {kp: 8.0, ki: 20.0}       # wheel speed loop [N m s/rad], [N m/rad]
