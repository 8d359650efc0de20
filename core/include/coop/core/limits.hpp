#pragma once
// Every size limit of a scenario, in one place: the scenario loader (`coop validate`) refuses what a run
// would refuse later, and the DDS topics are sized from the same numbers (the DDS layer checks its IDL
// constants against these at compile time). docs/scenario.md lists them.
namespace coop::limits {

constexpr int kBaseJoints = 3;  ///< x, y, yaw of the mecanum base
/// Joints of one agent: the solvers evaluate a stage on stack scratch of this size (and the exact
/// derivatives' dual numbers carry this many inputs).
constexpr int kMaxJoints = 12;
constexpr int kMaxLinksDnmpc = kMaxJoints - kBaseJoints;  ///< arm links of one agent under DNMPC
/// Arm links of one agent under CNMPC: its RK4 flow's Jacobian carries the joints and the 5-D object pose
/// on scratch of kMaxJoints + 2.
constexpr int kMaxLinksCnmpc = 6;
constexpr int kMaxAgents = 64;
constexpr int kMaxObstacles = 256;
/// Sampling periods of the horizon: an ObjectPlan carries the N + 1 predicted poses.
constexpr int kMaxHorizon = 200;

}  // namespace coop::limits
