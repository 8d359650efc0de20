#pragma once
// When a controller's command takes effect, as the controller itself can tell on its own clock (the real-time
// clock; on the lock-step clock the plant waits for the commands and the latency is zero): the time from the
// arrival of the state a command answers to the command's sending, the median of the last `window` cycles (a
// quiet machine's cycles vary by a fraction of a millisecond; the median ignores the odd slow one), 0 before
// the first. The controller plans the next cycle over it (control::DnmpcAgent::plan_latency): known before
// the next state arrives, so the real-time iteration's preparation can use it.
// What no clock of the controller sees is left out: the transports of the state to it and of the command to
// the robot (~0.1 ms each on one host). No clock of its own: the caller passes the times (s, any monotonic
// origin).
#include <deque>

namespace coop::policy {

class CommandLatency {
 public:
  /// `window`: the cycles the median runs over (>= 1); `bound_s`: the largest latency taken (a cycle that took
  /// longer is a stall, not a latency to plan with), > 0.
  CommandLatency(int window, double bound_s);
  /// A cycle's state arrived at `arrival` and its command was sent at `sent` (a send before the arrival is
  /// ignored: not one cycle's times).
  void record(double arrival, double sent);
  /// The median latency of the window, within [0, bound_s]; 0 before the first cycle.
  double estimate_s() const;

 private:
  int window_;
  double bound_s_;
  std::deque<double> latencies_;  // the newest last
};

}  // namespace coop::policy
