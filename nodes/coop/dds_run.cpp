#include "dds_run.hpp"

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <thread>

#include "coop/dds/messages.hpp"
#include "coop/core/files.hpp"
#include "coop/core/names.hpp"
#include "device_files.hpp"
#include "run_record.hpp"

#include <nlohmann/json.hpp>
#include <cmath>
#include <sstream>

extern char** environ;

namespace coop::dds_run {
namespace {

struct Child {
  std::string name;
  pid_t pid = -1;
  bool exited = false;
  int status = 0;
};

pid_t spawn(const std::string& exe, const std::vector<std::string>& args, const std::string& log_path) {
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(exe.c_str()));
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw Error("coop run: cannot start " + exe + ": " + std::strerror(rc));
  return pid;
}

/// The last `lines` lines of a participant's log, each indented: what a user (or a CI log) needs to see why
/// it failed without opening the run directory.
std::string log_tail(const std::string& path, std::size_t lines = 12) {
  std::ifstream in(path);
  std::deque<std::string> last;
  for (std::string line; std::getline(in, line);) {
    last.push_back(line);
    if (last.size() > lines) last.pop_front();
  }
  std::string out;
  for (const auto& l : last) out += "    " + l + "\n";
  return out;
}

std::string describe_exit(int status) {
  if (WIFSIGNALED(status)) return std::string("killed by signal ") + std::to_string(WTERMSIG(status));
  return "exited with status " + std::to_string(WEXITSTATUS(status));
}

/// Names the failed participant ("participant agent-1 exited with status 3 (log: DIR/logs/agent-1.log)") and
/// keeps the end of its log.
void note_failure(Result& result, const Child& c, const std::string& out_dir) {
  const std::string log = out_dir + "/logs/" + c.name + ".log";
  result.failure = "participant " + c.name + " " + describe_exit(c.status) + " (log: " + log + ")";
  result.failure_log_tail = log_tail(log);
}

// Ends every child still running: SIGTERM, then SIGKILL after `grace_s`.
void end_children(std::vector<Child>& children, double grace_s) {
  for (auto& c : children)
    if (!c.exited) kill(c.pid, SIGTERM);
  const double deadline = dds::monotonic_s() + grace_s;
  for (;;) {
    bool all = true;
    for (auto& c : children)
      if (!c.exited) {
        if (waitpid(c.pid, &c.status, WNOHANG) == c.pid) {
          c.exited = true;
        } else {
          all = false;
        }
      }
    if (all) return;
    if (dds::monotonic_s() > deadline) break;
    usleep(20000);
  }
  for (auto& c : children)
    if (!c.exited) {
      kill(c.pid, SIGKILL);
      waitpid(c.pid, &c.status, 0);
      c.exited = true;
    }
}

// Waits (bounded) for a file a child writes; false when the child ended first or the time ran out.
bool wait_for_file(const std::string& path, Child& child, double timeout_s) {
  const double deadline = dds::monotonic_s() + timeout_s;
  while (!std::filesystem::exists(path)) {
    if (waitpid(child.pid, &child.status, WNOHANG) == child.pid) {
      child.exited = true;
      return false;
    }
    if (dds::monotonic_s() > deadline) return false;
    usleep(20000);
  }
  usleep(20000);  // written whole (a few bytes, one write)
  return true;
}

}  // namespace

std::string loopback_profile() {
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
         "<CycloneDDS xmlns=\"https://cdds.io/config\"><Domain Id=\"any\"><General><Interfaces>"
         "<NetworkInterface name=\"lo\"/></Interfaces><AllowMulticast>false</AllowMulticast></General>"
         "<Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>100</MaxAutoParticipantIndex>"
         "<Peers><Peer Address=\"localhost\"/></Peers></Discovery></Domain></CycloneDDS>\n";
}

Result run(const scenario::Scenario& sc, const Options& o, run::Recorder& recorder,
           const std::function<void(const sim::Progress&)>& progress) {
  namespace fs = std::filesystem;
  const double start = dds::monotonic_s();
  const std::string profile = o.out_dir + "/cyclonedds.xml";
  std::ofstream(profile) << loopback_profile();
  setenv("CYCLONEDDS_URI", ("file://" + fs::absolute(profile).string()).c_str(), 1);
  fs::create_directories(o.out_dir + "/logs");

  dds::Participant participant(o.domain, dds::Security::in(o.security_dir, kRecorderName));
  dds::Topics topics(participant);
  RunRecord record(sc, dds::scenario_hash(o.scenario_path), participant, topics, recorder, progress, start);

  std::vector<std::string> common = {"--scenario", o.scenario_path, "--domain", std::to_string(o.domain),
                                     "--lockstep-timeout", std::to_string(o.lockstep_timeout_s)};
  if (!o.security_dir.empty()) common.insert(common.end(), {"--security-dir", fs::absolute(o.security_dir).string()});
  std::vector<Child> children;
  auto start_child = [&](const std::string& name, const std::string& exe, std::vector<std::string> extra) {
    std::vector<std::string> args = common;
    args.insert(args.end(), extra.begin(), extra.end());
    children.push_back({name, spawn(o.bin_dir + "/" + exe, args, o.out_dir + "/logs/" + name + ".log")});
  };
  if (o.devices) {  // the world first: it makes the devices the actuators open and the QTM server
    const std::string dir = fs::absolute(o.out_dir + "/devices").string();
    fs::create_directories(dir);
    device_files::write_robot_configs(sc, dir, "");
    fs::remove(dir + "/qtm-port");
    std::vector<std::string> extra = {"--devices-dir", dir};
    if (!o.inject_device_fault.empty()) extra.insert(extra.end(), {"--inject-device-fault", o.inject_device_fault});
    start_child(kSimName, "coop-sim", extra);
    if (!wait_for_file(dir + "/qtm-port", children.back(), 20.0)) {
      Result r;
      r.exit_code = code(ExitCode::participant_failed);
      note_failure(r, children.back(), o.out_dir);
      r.failure = "the simulated devices did not come up: " + r.failure;
      end_children(children, 2.0);
      return r;
    }
    std::ifstream port_file(dir + "/qtm-port");
    int port = 0;
    port_file >> port;
    write_text_file(dir + "/mocap.yaml", device_files::mocap_config(sc, "127.0.0.1", port));
    start_child(kMocapName, "coop-mocap", {"--config", dir + "/mocap.yaml"});
    for (const auto& a : sc.agents)
      start_child(actuator_name(a.id), "coop-actuator", {"--robot", dir + "/robot-" + std::to_string(a.id) + ".yaml", "--exit-on-stop"});
  }
  std::vector<std::string> silence;
  if (o.inject_controller_silence >= 0) silence = {"--inject-silence-from", std::to_string(o.inject_controller_silence)};
  if (sc.scheme == scenario::Scheme::dnmpc) {
    for (const auto& a : sc.agents) {
      std::vector<std::string> extra = {"--agent", std::to_string(a.id)};
      extra.insert(extra.end(), silence.begin(), silence.end());
      if (o.plan_wait_s >= 0) extra.insert(extra.end(), {"--plan-wait", std::to_string(o.plan_wait_s)});
      if (a.priority == 1 && o.inject_leader_plan_delay_s > 0)
        extra.insert(extra.end(), {"--inject-plan-delay", std::to_string(o.inject_leader_plan_delay_s)});
      start_child(participant_name(a.id), "coop-agent", extra);
    }
  } else {
    start_child(kCnmpcName, "coop-cnmpc", silence);
  }
  if (!o.devices) start_child(kSimName, "coop-sim", {});

  const int steps = sc.steps();
  Result result;
  const double overall_deadline = start + 60.0 + steps * o.lockstep_timeout_s;
  bool drained_after_exit = false;  // the readers were taken once more after every participant ended
  bool stalled = false;             // fault injection: the recorder stall happened

  while (!record.done()) {
    if (dds::stop_requested()) {
      result.exit_code = code(ExitCode::participant_failed);
      result.failure = "interrupted";
      break;
    }
    if (o.inject_recorder_stall_s > 0 && record.next_cycle() == 10 && !stalled) {  // fault injection: a starved recorder
      stalled = true;
      std::this_thread::sleep_for(std::chrono::duration<double>(o.inject_recorder_stall_s));
    }
    record.take();
    if (result.failure.empty()) result.failure = record.failure();
    if (record.done()) break;
    // a participant that ends before the run has is a failure
    bool all_exited = true;
    for (auto& c : children) {
      if (!c.exited && waitpid(c.pid, &c.status, WNOHANG) == c.pid) {
        c.exited = true;
        const bool ok = WIFEXITED(c.status) && WEXITSTATUS(c.status) == 0;
        if (ok && !record.finished()) record.take();  // it may have ended on a "finished" this loop has not taken yet
        if (!(record.finished() && ok) && result.failure.empty())
          note_failure(result, c, o.out_dir);
      }
      all_exited = all_exited && c.exited;
    }
    if (record.finished() && all_exited) record.all_ended();
    // every participant has finished and ended: what they sent is in (they wait for its acknowledgement), so
    // after one more pass over the readers a cycle still missing will never come
    if (record.finished() && all_exited && result.failure.empty()) {
      if (drained_after_exit)
        result.failure = "the record is missing cycle " + std::to_string(record.next_cycle()) + " of " + std::to_string(steps) +
                         ": its samples never reached coop";
      drained_after_exit = true;
    }
    if (!result.failure.empty()) {
      result.exit_code = code(ExitCode::participant_failed);
      record.stop_team(result.failure);
      break;
    }
    if (dds::monotonic_s() > overall_deadline) {
      result.exit_code = code(ExitCode::participant_failed);
      result.failure = "the run did not finish in time (cycle " + std::to_string(record.next_cycle()) + " of " +
                       std::to_string(steps) + ")";
      record.stop_team(result.failure);
      break;
    }
    record.waitset().wait(0.05);
  }
  // let the participants end by themselves (they got Stop), then make sure; what they still send (a stopped
  // run's last cycles) goes into the record
  const double grace_deadline = dds::monotonic_s() + 5.0;
  while (dds::monotonic_s() < grace_deadline) {
    record.take();
    bool all = true;
    for (auto& c : children)
      if (!c.exited) {
        if (waitpid(c.pid, &c.status, WNOHANG) == c.pid) {
          c.exited = true;
          if (result.exit_code == 0 && !(WIFEXITED(c.status) && WEXITSTATUS(c.status) == 0)) {
            result.exit_code = code(ExitCode::participant_failed);
            note_failure(result, c, o.out_dir);
          }
        } else {
          all = false;
        }
      }
    if (all) break;
    usleep(20000);
  }
  end_children(children, 2.0);
  record.all_ended();
  record.take_final_counts();
  result.summary = record.summary(o.devices ? "dds+devices" : "dds", dds::monotonic_s() - start, o.devices, o.inject_device_fault,
                                  o.out_dir + "/devices/devices.json");
  return result;
}

}  // namespace coop::dds_run
