#pragma once
// The names and codes every part of coop shares: the participants' names and the processes' exit codes.
// Kept as enums and ints inside; turned into text only at the edges (files, IDL strings, logs).
#include <initializer_list>
#include <optional>
#include <string>

namespace coop {

/// The value among `values` whose to_string() is `text` (an enum's name at the file and IDL edge), or none.
template <class Enum>
std::optional<Enum> parse_name(const std::string& text, std::initializer_list<Enum> values) {
  for (Enum v : values)
    if (to_string(v) == text) return v;
  return std::nullopt;
}

/// Exit codes of `coop` and of every participant (docs/architecture.md).
enum class ExitCode : int {
  ok = 0,
  task_failed = 1,         ///< coop run: the run ended, its task was not met (not converged, a bound broken)
  bad_input = 2,           ///< a scenario file, a command line or a configuration is wrong (named on stderr)
  participant_failed = 3,  ///< a participant failed, was stopped, or lost a peer; the team was stopped
  output_failed = 4,       ///< coop run: the run's files could not be written (the file is named on stderr)
};
constexpr int code(ExitCode c) { return static_cast<int>(c); }

/// The name of the centralized controller's participant.
inline const std::string kCnmpcName = "cnmpc";
/// The name of the simulated plant's participant.
inline const std::string kSimName = "sim";
/// The name of `coop run`'s own participant (the recorder).
inline const std::string kRecorderName = "coop";
/// The name of agent `agent_id`'s participant (its DNMPC controller): "agent-<id>".
inline std::string participant_name(int agent_id) { return "agent-" + std::to_string(agent_id); }

/// The name of robot `agent_id`'s actuator participant (its drivers, on its Pi): "actuator-<id>".
inline std::string actuator_name(int agent_id) { return "actuator-" + std::to_string(agent_id); }
/// The source of an operator's e-stop (`coop stop`, or any DDS program an operator uses): "operator:<name>".
inline const std::string kOperatorSourcePrefix = "operator:";
inline std::string operator_stop_source(const std::string& operator_name) { return kOperatorSourcePrefix + operator_name; }
/// The name of the motion-capture participant.
inline const std::string kMocapName = "mocap";

}  // namespace coop
