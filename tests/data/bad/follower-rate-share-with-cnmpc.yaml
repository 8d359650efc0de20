# Thesis section 5.2.1 (Wang 2018): kinematic system, centralized NMPC, in simulation.
# Converted from decimetres to SI as docs/model.md says: lengths x 0.1, weights on lengths x 100.
# The thesis' 4-D object pose [x, y, z, roll] is the 5-D [x, y, z, roll, yaw] here with the yaw rate bounded
# to 0 (model.md: dropping yaw lets the two bases yaw apart). a2's open bound eps is 0.05 rad.
# The thesis gives no object bound; 0.04 m makes the avoidance active (model.md).
name: thesis-5.2.1-kinematic-cnmpc
model: kinematic
scheme: cnmpc
sampling_time: 0.1        # s
horizon: 3
duration: 20.0            # s
goal_tolerance: {position: 0.01, angle: 0.03}
object:
  bounding_radius: 0.04   # m
agents:
  - id: 1
    priority: 1
    links: [0.1513, 0.1432, 0.115]
    grasp_offset: [0, 0, 0.065]
    grasp_rotation: [0, 0, 0]
    initial: [0, 0, 0, 0, 0.7853981634, 0.7853981634]
    goal:    [1.0, 0, 0, 0, 0.7853981634, 0.7853981634]
    state_min: [-.inf, -.inf, -6.2831853072, -1.5707963268, 0.05, -1.5707963268]
    state_max: [ .inf,  .inf,  6.2831853072,  1.5707963268, 1.5707963268, 1.5707963268]
  - id: 2
    priority: 2
    links: [0.1513, 0.1432, 0.115]
    grasp_offset: [0, 0, 0.065]
    grasp_rotation: [3.1415926536, 0, 0]
    initial: [0, -0.56252, 0, 0, -0.7853981634, -0.7853981634]
    goal:    [1.0, -0.56252, 0, 0, -0.7853981634, -0.7853981634]
    state_min: [-.inf, -.inf, -6.2831853072, -1.5707963268, -1.5707963268, -1.5707963268]
    state_max: [ .inf,  .inf,  6.2831853072,  1.5707963268, -0.05, 1.5707963268]
obstacles:
  - {center: [0.3, -0.28126, 0.35], radius: 0.07071}   # m
cnmpc:
  object_goal: [1.0, -0.28126, 0.25256, 1.5707963268, 0.0]
  # object twist [vx, vy, vz (m/s), roll rate, yaw rate (rad/s)]: thesis 2, 0.4, 0.4 dm/s and 0.02 rad/s
  input_min: [-0.2, -0.04, -0.04, -0.02, 0.0]
  input_max: [ 0.2,  0.04,  0.04,  0.02, 0.0]
  # [object pose (5), q_1 (6), q_2 (6)]: thesis diag{1,1,1,1, 1,1,1,20,20,20, 1,1,1,20,20,20}
  Q: [100, 100, 100, 1, 1,  100, 100, 1, 20, 20, 20,  100, 100, 1, 20, 20, 20]
  P: [100, 100, 100, 1, 1,  100, 100, 1, 20, 20, 20,  100, 100, 1, 20, 20, 20]
  R: [100, 100, 200, 2, 1]   # thesis diag{1, 1, 2, 2}, plus the yaw rate
simulation:
  clock: lockstep
  noise: {position_std: 0.0, angle_std: 0.0}
  delay: 0.0
  seed: 1
controller:
  follower_rate_share: 0.8
