# Thesis section 5.1.2 (Wang 2018): dynamic system, decentralized NMPC, in simulation (already in metres).
# Agent state [q (6), qdot (6)]; Q = P = 0.5 I_12, R = 0.5 I_6, horizon 5, as in the thesis.
# The thesis gives no masses or inertias (model.md); the values below are ours, as in 5.1.1. The coupling
# bound eps ("arbitrary small") is 2 cm / 0.02 rad; a2's open bound eps is 0.05 rad.
name: thesis-5.1.2-dynamic-dnmpc
model: dynamic
scheme: dnmpc
sampling_time: 0.1        # s
horizon: 5
duration: 40.0            # s
goal_tolerance: {position: 0.05, angle: 0.03}
# pose within 2 cm / 0.02 rad of the leader's, its rate within 0.02 m/s / 0.02 rad/s (the thesis: "arbitrary small")
coupling_tolerance: {position: 0.02, angle: 0.02, velocity: 0.02, angular_velocity: 0.02}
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
    input_min: [-5, -5, -5, -5, -5, -5]   # joint accelerations q'': m/s^2 x 2, rad/s^2 x 4 (not torques)
    input_max: [ 5,  5,  5,  5,  5,  5]
    Q: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
    P: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
    R: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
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
    input_min: [-5, -5, -5, -5, -5, -5]
    input_max: [ 5,  5,  5,  5,  5,  5]
    Q: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
    P: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
    R: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
    base_mass: 10.0
    base_inertia: 0.5
    link_masses: [0.2, 1.0, 1.0]
    load_share: 0.5
obstacles:
  - {center: [2.5, -2.2071, 1.2], radius: 0.7071}   # m
controller:
  # the full closed chain is not the prediction: the agents' commands agree only to the coupling tolerance, the
  # constraint forces resolve the rest, and without margins the object passed 1.2 mm into the obstacle and
  # agent 2's a2 2.5 mrad past its bound (measured; the linearized plant, the thesis' loop, needs none)
  obstacle_margin: 0.005  # m
  state_margin: 0.01      # m, rad: the controllers keep the state bounds tightened by this
simulation:
  clock: lockstep
  noise: {position_std: 0.0, angle_std: 0.0}
  delay: 0.0
  seed: 1
