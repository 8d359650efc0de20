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
agents: []
obstacles:
  - {center: [0.3, -0.28126, 0.35], radius: 0.07071}   # m
simulation:
  clock: lockstep
  noise: {position_std: 0.0, angle_std: 0.0}
  delay: 0.0
  seed: 1
