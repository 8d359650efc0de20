#include "coop/policy/command_latency.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "coop/core/error.hpp"

namespace coop::policy {

CommandLatency::CommandLatency(int window, double bound_s) : window_(window), bound_s_(bound_s) {
  if (window < 1) throw Error("CommandLatency: the window must hold at least one cycle");
  if (!(bound_s > 0.0) || !std::isfinite(bound_s)) throw Error("CommandLatency: the bound must be a positive time");
}

void CommandLatency::record(double arrival, double sent) {
  if (!(sent >= arrival)) return;
  latencies_.push_back(std::min(sent - arrival, bound_s_));
  if (static_cast<int>(latencies_.size()) > window_) latencies_.pop_front();
}

double CommandLatency::estimate_s() const {
  if (latencies_.empty()) return 0.0;
  std::vector<double> sorted(latencies_.begin(), latencies_.end());
  const auto mid = sorted.begin() + static_cast<long>(sorted.size() / 2);
  std::nth_element(sorted.begin(), mid, sorted.end());
  if (sorted.size() % 2 == 1) return *mid;
  return 0.5 * (*mid + *std::max_element(sorted.begin(), mid));
}

}  // namespace coop::policy
