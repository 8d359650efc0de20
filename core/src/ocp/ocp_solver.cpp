#include "coop/ocp/ocp_solver.hpp"

namespace coop::ocp {

StageTrajectory StageTrajectory::shifted() const {
  StageTrajectory out = *this;
  const int n = static_cast<int>(inputs.size());
  for (int k = 0; k + 1 < n; ++k) {
    out.states[k] = states[k + 1];
    out.inputs[k] = inputs[k + 1];
    if (!dynamics.empty()) out.dynamics[k] = dynamics[k + 1];
  }
  if (n > 0) out.states[n - 1] = states[n];  // the last state and input are repeated
  if (!rows.empty())
    for (int k = 0; k < n; ++k)
      if (rows[k].size() == rows[k + 1].size()) out.rows[k] = rows[k + 1];
  return out;
}

}  // namespace coop::ocp
