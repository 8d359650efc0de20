#pragma once
// One scenario run in process with its record: what the closed-loop tests share.
#include <memory>
#include <string>

#include "coop/run/recorder.hpp"
#include "coop/sim/inproc_run.hpp"

namespace coop_test {

const std::string kScenarios = std::string(COOP_SOURCE_DIR) + "/scenarios/";

struct LoopRun {
  coop::scenario::Scenario scenario;
  std::unique_ptr<coop::run::Recorder> recorder;
  coop::run::Summary summary;
};

inline LoopRun run_scenario(coop::scenario::Scenario sc) {
  LoopRun r;
  r.scenario = std::move(sc);
  r.recorder = std::make_unique<coop::run::Recorder>(r.scenario);
  r.summary = coop::sim::run_inproc(r.scenario, *r.recorder).summary;
  return r;
}

}  // namespace coop_test
