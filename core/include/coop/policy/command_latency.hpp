#pragma once
// When a controller's command takes effect, as the controller itself can tell on its own clock (the real-time
// clock; on the lock-step clock the plant waits for the commands and the latency is zero). A command acts the
// latency after the instant its state describes: the wait from the state's arrival to the step's start (a
// DNMPC follower waits for the higher ranks' plans; known exactly when the step starts), then the step itself
// until its command is sent: the median over the last `window` steps (a quiet machine's steps vary by a
// fraction of a millisecond; the median ignores the odd slow one), 0 before the first. The controller plans
// over it (control::DnmpcAgent::plan_latency).
// What no clock of the controller sees is left out: the transports of the state to it and of the command to
// the robot (~0.1 ms each on one host). No clock of its own: the caller passes the times (s, any monotonic
// origin).
#include <deque>

namespace coop::policy {

class CommandLatency {
 public:
  /// `window`: the steps the median runs over (>= 1); `bound_s`: the largest latency taken (a step or wait
  /// that took longer is a stall, not a latency to plan with), > 0.
  CommandLatency(int window, double bound_s);
  /// A step starts at `t` (its inputs are in).
  void step_started(double t);
  /// Its command was sent at `t` (a send without a started step, or before its start, is ignored).
  void command_sent(double t);
  /// The latency of a command answering a state that arrived at `arrival`, from a step starting at `now`:
  /// the wait since the arrival (0 for an arrival after now) + the median step, within [0, bound_s].
  double after(double arrival, double now) const;
  /// The median step (start to send) of the window, 0 before the first.
  double step_s() const;

 private:
  int window_;
  double bound_s_;
  double started_ = -1.0;     // < 0: no step under way
  std::deque<double> steps_;  // the newest last
};

}  // namespace coop::policy
