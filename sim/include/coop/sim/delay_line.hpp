#pragma once
// The transport delay between the plant and its controllers, in whole sampling periods: the controllers of
// period k see the measurement of period k - d, d = round(delay / sampling time); before d periods have
// passed, the first measurement. Used by the in-process loop and by the simulated plant's participant alike.
#include <cmath>
#include <deque>
#include <vector>

#include <Eigen/Core>

namespace coop::sim {

class DelayLine {
 public:
  DelayLine(double delay_s, double sampling_time_s)
      : periods_(static_cast<int>(std::lround(delay_s / sampling_time_s))) {}
  int periods() const { return periods_; }
  /// The measurement of this period in; the one the controllers see now out.
  const std::vector<Eigen::VectorXd>& push(std::vector<Eigen::VectorXd> measurement) {
    line_.push_back(std::move(measurement));
    if (static_cast<int>(line_.size()) > periods_ + 1) line_.pop_front();
    return line_.front();
  }

 private:
  int periods_;
  std::deque<std::vector<Eigen::VectorXd>> line_;
};

}  // namespace coop::sim
