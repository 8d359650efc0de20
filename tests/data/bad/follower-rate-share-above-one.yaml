# Thesis section 5.2.2 (Wang 2018): kinematic system, decentralized NMPC, in simulation.
# Converted from decimetres to SI as docs/model.md says: lengths x 0.1, weights on lengths x 100.
# The thesis' weights (Q = P = I, R = diag{1,1,1,10,10,10}) converge slowly (model.md): the goal tolerance
# matches what its figures show (1 cm, 0.03 rad). The coupling bound eps ("arbitrary small" in 5.2.2) is the
# experiment's 0.15 dm and 0.05 rad (6.3.2), the thesis' only numbers for it: with 5 mm the follower cannot
# keep up while the leader dips under the obstacle, and the hard follower problem turns infeasible.
# a2's open bound eps is 0.05 rad. The thesis gives no object bound; 0.04 m makes the avoidance active.
name: thesis-5.2.2-kinematic-dnmpc
model: kinematic
scheme: dnmpc
sampling_time: 0.1        # s
horizon: 3
duration: 20.0            # s
goal_tolerance: {position: 0.01, angle: 0.03}
coupling_tolerance: {position: 0.015, angle: 0.05}   # the thesis' only numbers for eps (experiment, 6.3.2)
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
    input_min: [-0.2, -0.2, -0.7, -0.7, -0.7, -0.7]   # m/s, m/s, rad/s x 4
    input_max: [ 0.2,  0.2,  0.7,  0.7,  0.7,  0.7]
    Q: [100, 100, 1, 1, 1, 1]
    P: [100, 100, 1, 1, 1, 1]
    R: [100, 100, 1, 10, 10, 10]
  - id: 2
    priority: 2
    links: [0.1513, 0.1432, 0.115]
    grasp_offset: [0, 0, 0.065]
    grasp_rotation: [3.1415926536, 0, 0]
    initial: [0, -0.56252, 0, 0, -0.7853981634, -0.7853981634]
    goal:    [1.0, -0.56252, 0, 0, -0.7853981634, -0.7853981634]
    state_min: [-.inf, -.inf, -6.2831853072, -1.5707963268, -1.5707963268, -1.5707963268]
    state_max: [ .inf,  .inf,  6.2831853072,  1.5707963268, -0.05, 1.5707963268]
    input_min: [-0.2, -0.2, -0.7, -0.7, -0.7, -0.7]
    input_max: [ 0.2,  0.2,  0.7,  0.7,  0.7,  0.7]
    Q: [100, 100, 1, 1, 1, 1]
    P: [100, 100, 1, 1, 1, 1]
    R: [100, 100, 1, 10, 10, 10]
obstacles:
  - {center: [0.3, -0.28126, 0.35], radius: 0.07071}   # m
simulation:
  clock: lockstep
  noise: {position_std: 0.0, angle_std: 0.0}
  delay: 0.0
  seed: 1
controller:
  follower_rate_share: 1.5
