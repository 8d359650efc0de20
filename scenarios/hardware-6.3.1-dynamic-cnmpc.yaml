# The dynamic CNMPC on the lab's hardware: the thesis' 6.3.1 experiment (two WidowX arms on Nexus 10011
# mecanum bases carrying the 13 x 7.5 x 3 cm box past the obstacle), with the hardware's masses, inertias and
# torque limits (docs/dynamics.md, "Hardware parameters"): link 1 carries the MX-64T elbow servo, link 2 the
# MX-28T wrist servo, link 3 two AX-12A and the gripper; the joint limits are half the stall torques at 12 V.
# The base's 4.5 kg / 0.11 kg m^2 and its force limits are estimates (weigh it). Geometry, obstacle, goal and
# the pose weights as 6.3.1; the input is the object's acceleration.
name: hardware-6.3.1-dynamic-cnmpc
model: dynamic
scheme: cnmpc
sampling_time: 0.1        # s
horizon: 4
duration: 40.0            # s
goal_tolerance: {position: 0.01, angle: 0.03}
object:
  bounding_radius: 0.04   # m
  mass: 0.1               # kg: a filled paperboard box (the gripper's limit is 0.5 kg)
  inertia: [1.48e-4, 1.88e-4, 5.44e-5]   # kg m^2: 0.075 (O_x) x 0.03 (O_y) x 0.13 (O_z) m
agents:
  - id: 1
    priority: 1
    links: [0.1513, 0.1432, 0.115]
    grasp_offset: [0, 0, 0.065]
    grasp_rotation: [0, 0, 0]
    initial: [-0.8, 0, 0, 0, 0.7853981634, 0.7853981634]
    goal:    [1.0, 0, 0, 0, 0.7853981634, 0.7853981634]
    state_min: [-.inf, -.inf, -6.2831853072, -1.5707963268, 0.05, -1.5707963268]
    state_max: [ .inf,  .inf,  6.2831853072,  1.5707963268, 1.5707963268, 1.5707963268]
    base_mass: 4.5        # kg: chassis, wheels, motors, battery, Pi (estimate)
    base_inertia: 0.11    # kg m^2: a uniform 0.40 x 0.36 m plate
    link_masses: [0.19, 0.112, 0.16]            # kg
    link_com: [0.127, 0.118, 0.058]             # m from each link's joint: the servo at the distal end
    link_inertia: [[4.0e-4, 4.0e-4, 5e-5], [2.2e-4, 2.2e-4, 3e-5], [1.8e-4, 1.8e-4, 4e-5]]   # kg m^2
    torque_min: [-20, -20, -4, -3, -3, -1.2]   # N (base x, y), N m (base yaw; the joints: half the stall torque)
    torque_max: [ 20,  20,  4,  3,  3,  1.2]
    load_share: 0.5
  - id: 2
    priority: 2
    links: [0.1513, 0.1432, 0.115]
    grasp_offset: [0, 0, 0.065]
    grasp_rotation: [3.1415926536, 0, 0]
    initial: [-0.8, -0.56252, 0, 0, -0.7853981634, -0.7853981634]
    goal:    [1.0, -0.56252, 0, 0, -0.7853981634, -0.7853981634]
    state_min: [-.inf, -.inf, -6.2831853072, -1.5707963268, -1.5707963268, -1.5707963268]
    state_max: [ .inf,  .inf,  6.2831853072,  1.5707963268, -0.05, 1.5707963268]
    base_mass: 4.5
    base_inertia: 0.11
    link_masses: [0.19, 0.112, 0.16]
    link_com: [0.127, 0.118, 0.058]
    link_inertia: [[4.0e-4, 4.0e-4, 5e-5], [2.2e-4, 2.2e-4, 3e-5], [1.8e-4, 1.8e-4, 4e-5]]
    torque_min: [-20, -20, -4, -3, -3, -1.2]
    torque_max: [ 20,  20,  4,  3,  3,  1.2]
    load_share: 0.5
obstacles:
  - {center: [0.3, -0.28126, 0.35], radius: 0.07071}   # m
cnmpc:
  object_goal: [1.0, -0.28126, 0.25256, 1.5707963268, 0.0]
  # object acceleration [x, y, z (m/s^2), roll, yaw (rad/s^2)]
  input_min: [-0.5, -0.2, -0.2, -0.2, 0.0]
  input_max: [ 0.5,  0.2,  0.2,  0.2, 0.0]
  # [object pose (5), object velocity (5), q_1 (6), q_2 (6)]: 6.3.1's pose and joint weights, the velocities 10
  Q: [100, 100, 100, 1, 1,  10, 10, 10, 10, 10,  100, 100, 1, 20, 20, 20,  100, 100, 1, 20, 20, 20]
  P: [100, 100, 100, 1, 1,  10, 10, 10, 10, 10,  100, 100, 1, 20, 20, 20,  100, 100, 1, 20, 20, 20]
  R: [10, 10, 20, 2, 1]
controller:
  obstacle_margin: 0.002  # m
simulation:
  clock: lockstep
  noise: {position_std: 0.0, angle_std: 0.0}
  delay: 0.0
  seed: 1
