#pragma once
// The DNMPC handoff of one follower (or a leader that avoids nobody: it awaits nothing): which plans of the
// higher ranks it uses for the cycle its state belongs to, and when it stops waiting for them. No transport
// and no clock of its own: the caller passes the time (s, any monotonic origin).
//
// Rules (docs/architecture.md, "Policies"), for the cycle k of the newest state not yet answered:
//  1. Each awaited agent's plans are kept by cycle, and at cycle k its newest of cycle k or older is the one
//     used (one of a later cycle waits for its cycle); a plan of cycle k from every awaited agent: solve.
//  2. The wait for them starts when the state of cycle k arrives; it lasts `startup_wait_s` until a plan from
//     every awaited agent has arrived once (the first plans come from a cold solve), `plan_wait_s` after.
//  3. Past the wait, each awaited plan is used moved on by its age (k - its cycle) and the handoff is late
//     (counted, and the plan flagged a fallback); a plan whose age is the horizon or more is not usable, and a
//     plan never received counts as one of cycle -1.
//  4. Late with an unusable plan: stop the robot (and the team). Late with a plan missing that would still be
//     young enough (the first handoff is late by less than the horizon): hold still this cycle.
//  5. A state of a cycle already answered, or older, is ignored.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "coop/policy/object_plan.hpp"

namespace coop::policy {

class PlanHandoff {
 public:
  struct Settings {
    int horizon = 0;              ///< N: a plan N or more periods old is not used
    double startup_wait_s = 0.0;  ///< the wait before every awaited agent's first plan has arrived
    double plan_wait_s = 0.0;     ///< the wait once it has
  };
  enum class Verdict { wait, solve, solve_late, hold_still, stop };
  struct Decision {
    Verdict verdict = Verdict::wait;
    std::uint32_t cycle = 0;
    std::map<int, ObjectPlan> plans;  ///< awaited agent id -> its plan as of `cycle` (solve, solve_late)
    std::string why;                  ///< hold_still, stop: what was missing
  };

  PlanHandoff(std::vector<int> awaited_agent_ids, Settings settings);
  const std::vector<int>& awaited() const { return awaited_; }

  /// This agent's state of `cycle` arrived at `t`: returns false (ignored) for a cycle already answered or older.
  bool state_arrived(std::uint32_t cycle, double t);
  /// A plan of `cycle` from `plan.agent_id` arrived; one from an agent not awaited is ignored. It is used from
  /// its cycle on (rule 3), never for an earlier one.
  void plan_arrived(std::uint32_t cycle, const ObjectPlan& plan);
  /// The cycle of the state waiting for an answer, if any.
  std::optional<std::uint32_t> pending() const { return pending_; }
  /// What to do at `t` about the pending cycle. Any verdict but `wait` answers it.
  Decision decide(double t);
  /// Handoffs that were late (rule 3), since construction.
  int late_handoffs() const { return late_; }

 private:
  /// The newest plan of `id` of cycle k or older (a plan of a later cycle is kept for its cycle, never used
  /// before it: on the real-time clock a higher rank's next plan may come before this agent's next state).
  const std::pair<const std::uint32_t, ObjectPlan>* usable(int id, std::uint32_t k) const;
  std::vector<int> awaited_;
  Settings settings_;
  std::map<int, std::map<std::uint32_t, ObjectPlan>> received_;  // awaited id -> its plans by cycle (the newest few)
  std::optional<std::uint32_t> pending_;
  long last_answered_ = -1;
  double waiting_since_ = 0.0;
  int late_ = 0;
};

}  // namespace coop::policy
