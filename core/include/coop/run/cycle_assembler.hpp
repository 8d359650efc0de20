#pragma once
// The record of a distributed run, cycle by cycle, from samples that arrive in any order (the true states,
// the commands' arrivals, the controllers' plans): which cycle is complete, and what it records. No transport
// and no clock of its own: the caller passes each sample with its time.
//
// Rules (docs/dds.md), for the next cycle k to record:
//  1. Every agent's true state of k is in.
//  2. k < N (the run's steps): the true states of k + 1 are in, carrying what the plant applied over k (a
//     command that came too late is the zero it applied), and the plans of k are in, or the plant is two
//     cycles on (a late plan is not waited for), or every participant has finished and ended (what they sent
//     is in: the last cycle has no cycle two on, and the plant's "finished" can overtake a last plan).
//  3. k = N: the final states alone.
//  4. Its cycle time: from the stamp of k's states to the arrival of its last command, or, when a command
//     never came, to the stamp of k + 1's states (the plant gave up and moved on).
//  5. Cycles are recorded in order, each once.
//  6. The dynamic model: the plant's sample of k is in too (rule 1), and what was applied over k comes from
//     the plant's sample of k + 1 (rule 2), not from the true states.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "coop/run/recorder.hpp"

namespace coop::run {

class CycleAssembler {
 public:
  /// `agents` robots (indices 0 .. agents-1), `controllers` plans per cycle, cycles 0 .. steps; `dynamic`:
  /// the record waits for the plant's samples (rule 6).
  CycleAssembler(int agents, int controllers, int steps, bool dynamic = false);

  /// Robot `agent`'s true state of `cycle` (stamped `stamp_s`); `applied_before`: what the plant applied over
  /// cycle - 1 (empty on cycle 0).
  void state(std::uint32_t cycle, std::size_t agent, const Eigen::VectorXd& q, const Eigen::VectorXd& applied_before,
             double stamp_s);
  /// Robot `agent`'s command of `cycle` arrived at `t_s` (the stamps' clock).
  void command(std::uint32_t cycle, std::size_t agent, double t_s);
  /// A controller's plan of `cycle` (by its name: one per controller and cycle).
  void plan(std::uint32_t cycle, const SolveSample& solve);
  /// The dynamic plant's sample of `cycle`, with every agent's input applied over cycle - 1 (empty at 0).
  void plant(std::uint32_t cycle, std::vector<Eigen::VectorXd> applied_before, DynamicSample sample);
  /// Every participant has finished and ended (rule 2).
  void all_ended() { all_ended_ = true; }

  struct Record {
    int cycle = 0;
    std::vector<Eigen::VectorXd> q;      ///< per agent
    std::vector<Eigen::VectorXd> rates;  ///< applied over the cycle (empty at the final cycle)
    std::vector<SolveSample> solves;     ///< by controller name
    double cycle_ms = 0.0;
    std::optional<DynamicSample> dynamics;  ///< the dynamic model's plant sample of the cycle
  };
  /// The next cycle, when it is complete (rules 1-5); call until it returns none.
  std::optional<Record> next();
  /// The cycle next() waits for (steps + 1 once all are out).
  int next_cycle() const { return next_; }
  bool done() const { return next_ > steps_; }

 private:
  struct Cycle {
    std::map<std::size_t, Eigen::VectorXd> q, applied_before;
    double states_stamp_s = 0.0;
    std::map<std::size_t, double> commands;  // agent -> arrival
    double last_command_s = 0.0;
    std::map<std::string, SolveSample> solves;
    std::optional<DynamicSample> plant;
    std::vector<Eigen::VectorXd> plant_applied_before;
  };
  std::size_t agents_, controllers_;
  bool dynamic_;
  int steps_;
  int next_ = 0;
  bool all_ended_ = false;
  std::map<std::uint32_t, Cycle> cycles_;
};

}  // namespace coop::run
