# Two obstacles on the object's way, decentralized: the thesis' 5.2.2 (its header says how its numbers were
# converted and why eps is 1.5 cm) with the second sphere of two-obstacles-kinematic-cnmpc below the path.
name: two-obstacles-kinematic-dnmpc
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
  - {center: [0.6, -0.28126, 0.15], radius: 0.07071}
simulation:
  clock: lockstep
  noise: {position_std: 0.0, angle_std: 0.0}
  delay: 0.0
  seed: 1
