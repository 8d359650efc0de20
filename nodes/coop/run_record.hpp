#pragma once
// What `coop` hears of a run over DDS, recorded: the true states, commands, plans and plant samples into a
// run::Recorder in cycle order (run::CycleAssembler's rules), the Stops, the participants' counts and the
// actuators' device counters. Used by `coop run --transport dds` (which also runs the participants) and by
// `coop record` (the recorder unit of a deployment, whose participants are services).
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "coop/dds/messages.hpp"
#include "coop/run/cycle_assembler.hpp"
#include "coop/run/recorder.hpp"
#include "coop/scenario/scenario.hpp"
#include "coop/sim/inproc_run.hpp"

namespace coop::dds_run {

class RunRecord {
 public:
  /// The readers keep every sample until taken (qos::record): a recorder descheduled for many cycles loses none.
  /// `start_s`: the run's start on dds::monotonic_s(), for the progress lines' wall time. `scenario_file_hash`
  /// (dds::scenario_hash of its file): the sim's Mission must be this one, or the record fails naming it.
  RunRecord(const scenario::Scenario& scenario, std::uint64_t scenario_file_hash, dds::Participant& participant,
            const dds::Topics& topics, run::Recorder& recorder, std::function<void(const sim::Progress&)> progress, double start_s);

  /// Takes everything that has arrived and records every complete cycle.
  void take();
  /// Records the cycles that are complete (take() does).
  void record_complete_cycles();
  /// Every participant has ended: a cycle still missing will never come (recorded as far as it goes).
  void all_ended();
  bool done() const { return assembler_.done(); }
  int next_cycle() const { return assembler_.next_cycle(); }
  /// A participant said "finished" (the last cycle is done).
  bool finished() const { return finished_; }
  /// The sim's last status has come (FINISHED, STOPPED or FAILED): its final counts (deadline misses) are in.
  bool sim_ended() const { return sim_ended_; }
  /// Whether any sample of the run has arrived.
  bool heard() const { return heard_; }
  /// Why the run failed as its participants said it (a Stop with another reason), or empty.
  const std::string& failure() const { return failure_; }
  /// Tells the team to stop (a Stop from the recorder).
  void stop_team(const std::string& reason);
  /// Wakes when a sample arrives.
  dds::WaitSet& waitset() { return waitset_; }
  /// Takes the participants' final statuses and the actuators' counters.
  void take_final_counts();
  /// The run's summary; `devices`: the actuators' device path goes in too (with `fault` and the simulated
  /// devices' report at `devices_report`, when there is one).
  run::Summary summary(const std::string& transport, double wall_time_s, bool devices, const std::string& fault = "",
                       const std::string& devices_report = "");

 private:
  void take_samples();
  void take_statuses();
  void take_stops();
  void take_mission();
  void take_actuators();
  void announce();

  const scenario::Scenario& sc_;
  run::Recorder& recorder_;
  std::function<void(const sim::Progress&)> progress_;
  double start_s_;
  bool dynamic_;
  int steps_;
  dds::Reader<coop_AgentState> true_reader_;
  dds::Reader<coop_AgentCommand> command_reader_;
  dds::Reader<coop_ObjectPlan> plan_reader_;
  dds::Reader<coop_PlantSample> plant_reader_;
  dds::Reader<coop_Stop> stop_reader_;
  dds::Writer<coop_Stop> stop_writer_;
  dds::Writer<coop_ParticipantStatus> status_writer_;  // READY once every stream of the run is matched, FINISHED at its end
  bool announced_ready_ = false, announced_first_cycle_ = false, announced_finished_ = false;
  std::set<std::string> first_cycle_;  // the streams of which a sample of cycle 0 came ("state 1", "plan agent-2", ...)
  dds::Reader<coop_ParticipantStatus> status_reader_;
  dds::Reader<coop_Mission> mission_reader_;
  std::uint64_t scenario_file_hash_;
  dds::Reader<coop_ActuatorStatus> actuator_reader_;
  dds::WaitSet waitset_;
  dds::SampleChecker checker_;
  run::CycleAssembler assembler_;
  std::map<std::uint32_t, std::size_t> index_;       // agent id -> its index in the scenario
  std::map<std::string, std::uint32_t> dropped_by_;  // participant -> invalid samples it dropped
  std::uint32_t deadline_misses_ = 0;                // reported by the sim
  std::vector<double> frame_to_state_ms_, command_to_wire_ms_;
  std::map<std::uint32_t, dds::ActuatorStatusSample> last_actuator_;  // agent id -> its newest status
  bool finished_ = false;
  bool sim_ended_ = false;
  bool heard_ = false;
  std::string failure_;
};

}  // namespace coop::dds_run
