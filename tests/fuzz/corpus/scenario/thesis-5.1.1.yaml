# Thesis section 5.1.1 (Wang 2018): dynamic system, centralized NMPC, in simulation (already in metres).
# The 4-D object pose is the 5-D [x, y, z, roll, yaw] here with the yaw acceleration bounded to 0.
# CNMPC state [x_o (5), v_o (5), q_1 (6), q_2 (6)]; Q = P = 10 I, R = 2 I as in the thesis.
# The thesis gives no masses or inertias (model.md); the values below are ours: links of uniform density
# 1 kg/m, a 10 kg base of 0.5 kg m^2, a 1 kg object 1.0 x 0.1 x 0.1 m (its long axis is O's z), equal
# load shares. The object's bound (0.1 m) is ours too; the straight path passes 0.29 m below the obstacle's
# centre, inside it, so avoidance is active regardless. a2's open bound eps is 0.05 rad.
name: thesis-5.1.1-dynamic-cnmpc
model: dynamic
scheme: cnmpc
sampling_time: 0.1        # s
horizon: 4
duration: 40.0            # s
goal_tolerance: {position: 0.05, angle: 0.03}
object:
  bounding_radius: 0.1    # m
  mass: 1.0               # kg
  inertia: [0.0842, 0.0842, 0.00167]   # kg m^2, principal, object frame
agents:
  - id: 1
    priority: 1
    links: [0.2, 1.0, 1.0]
    grasp_offset: [0, 0, 0.5]
    grasp_rotation: [0, 0, 0]
    initial: [0, 0, 0, 0, 0.7853981634, 0.7853981634]
    goal:    [5.0, 0, 0, 0, 0.7853981634, 0.7853981634]
    state_min: [-.inf, -.inf, -6.2831853072, -1.5707963268, 0.05, -1.5707963268]
    state_max: [ .inf,  .inf,  6.2831853072,  1.5707963268, 1.5707963268, 1.5707963268]
    base_mass: 10.0       # kg
    base_inertia: 0.5     # kg m^2
    link_masses: [0.2, 1.0, 1.0]   # kg
    load_share: 0.5
  - id: 2
    priority: 2
    links: [0.2, 1.0, 1.0]
    grasp_offset: [0, 0, 0.5]
    grasp_rotation: [3.1415926536, 0, 0]
    initial: [0, -4.4142, 0, 0, -0.7853981634, -0.7853981634]
    goal:    [5.0, -4.4142, 0, 0, -0.7853981634, -0.7853981634]
    state_min: [-.inf, -.inf, -6.2831853072, -1.5707963268, -1.5707963268, -1.5707963268]
    state_max: [ .inf,  .inf,  6.2831853072,  1.5707963268, -0.05, 1.5707963268]
    base_mass: 10.0
    base_inertia: 0.5
    link_masses: [0.2, 1.0, 1.0]
    load_share: 0.5
obstacles:
  - {center: [2.5, -2.2071, 1.2], radius: 0.7071}   # m
cnmpc:
  object_goal: [5.0, -2.2071, 0.9071, 1.5707963268, 0.0]
  # object acceleration [x, y, z (m/s^2), roll, yaw (rad/s^2)]: thesis |u| <= 5
  input_min: [-5, -5, -5, -5, 0.0]
  input_max: [ 5,  5,  5,  5, 0.0]
  Q: [10, 10, 10, 10, 10,  10, 10, 10, 10, 10,  10, 10, 10, 10, 10, 10,  10, 10, 10, 10, 10, 10]
  P: [10, 10, 10, 10, 10,  10, 10, 10, 10, 10,  10, 10, 10, 10, 10, 10,  10, 10, 10, 10, 10, 10]
  R: [2, 2, 2, 2, 2]
controller:
  # the plant is not the prediction: the controller's one RK4 step of q' = J^+ (v_o + t u) per period against
  # the plant's integration put the implied object 1.2e-7 m into the obstacle without a margin
  obstacle_margin: 0.001  # m
simulation:
  clock: lockstep
  noise: {position_std: 0.0, angle_std: 0.0}
  delay: 0.0
  seed: 1
