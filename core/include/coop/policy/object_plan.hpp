#pragma once
// What the controllers hand on and report, without the solvers: the DNMPC handoff's object plan, where a plan
// came from, and what one controller did in one period. The DDS layer and the run record use these alone, so
// a participant that only relays or records them does not link the OCP stack.
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "coop/model/agent.hpp"
#include "coop/ocp/solve_result.hpp"

namespace coop::policy {

/// Where the input applied this period came from: this period's solve, the previous plan moved on (a
/// fallback), or nothing left to apply (the robot is stopped).
/// Where a step's plan came from: solved now; the last plan moved on (its solve failed); none (hold still);
/// or, for a follower whose hard-coupled problem failed, solved with the coupling relaxed (it catches up).
enum class PlanSource { solved, fallback, stopped, recovering };
std::string to_string(PlanSource s);
std::optional<PlanSource> parse_plan_source(const std::string& text);

/// A DNMPC agent's plan as the next rank needs it (the ObjectPlan topic's content).
struct ObjectPlan {
  int agent_id = 0;
  int priority_rank = 0;
  std::vector<model::Pose5> object_poses;   ///< k = 0 .. N, from the agent's predicted states
  /// k = 0 .. N, J(q) q' of the predicted states (the dynamic DNMPC, whose followers couple to it too);
  /// empty for the kinematic model
  std::vector<model::Pose5> object_velocities;
  std::vector<Eigen::Vector3d> base_poses;  ///< k = 0 .. N, [xB, yB, psiB]
  /// The plan moved on by `by` sampling periods (a late plan used `by` periods after it was made); the last
  /// pose (and velocity) is held past the plan's end.
  ObjectPlan shifted(int by) const;
};

/// What one controller did in one sampling period.
struct SolveReport {
  std::string name;  ///< participant_name(): "agent-<id>" or "cnmpc"
  ocp::SolveResult result;
  PlanSource source = PlanSource::stopped;
  std::vector<model::Pose5> predicted_object_poses;  ///< the plan's object poses, k = 0 .. N
};

}  // namespace coop::policy
