#include "coop/policy/command_latency.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "coop/core/error.hpp"

namespace coop::policy {

CommandLatency::CommandLatency(int window, double bound_s) : window_(window), bound_s_(bound_s) {
  if (window < 1) throw Error("CommandLatency: the window must hold at least one step");
  if (!(bound_s > 0.0) || !std::isfinite(bound_s)) throw Error("CommandLatency: the bound must be a positive time");
}

void CommandLatency::step_started(double t) { started_ = std::isfinite(t) ? t : -1.0; }

void CommandLatency::command_sent(double t) {
  if (started_ < 0.0 || !(t >= started_)) return;
  steps_.push_back(std::min(t - started_, bound_s_));
  if (static_cast<int>(steps_.size()) > window_) steps_.pop_front();
  started_ = -1.0;
}

double CommandLatency::step_s() const {
  if (steps_.empty()) return 0.0;
  std::vector<double> sorted(steps_.begin(), steps_.end());
  const auto mid = sorted.begin() + static_cast<long>(sorted.size() / 2);
  std::nth_element(sorted.begin(), mid, sorted.end());
  if (sorted.size() % 2 == 1) return *mid;
  return 0.5 * (*mid + *std::max_element(sorted.begin(), mid));
}

double CommandLatency::after(double arrival, double now) const {
  const double waited = now > arrival ? now - arrival : 0.0;
  return std::clamp(waited + step_s(), 0.0, bound_s_);
}

}  // namespace coop::policy
