// `coop validate` as a user runs it: OK for the shipped scenarios (exit 0), exit 2 and the key named for
// every file of the bad-input table.
#include <gtest/gtest.h>

#include "run_coop.hpp"
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace {

using Result = coop_test::CommandResult;
inline Result run(const std::string& args) { return coop_test::run_coop(args); }

const std::string kSource = COOP_SOURCE_DIR;

}  // namespace

TEST(CoopValidate, ShippedScenariosAreAllOk) {
  const Result r = run("validate " + kSource + "/scenarios/*.yaml");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  size_t oks = 0, files = 0;
  for (size_t pos = r.output.find("OK "); pos != std::string::npos; pos = r.output.find("OK ", pos + 1)) ++oks;
  for (const auto& e : std::filesystem::directory_iterator(kSource + "/scenarios"))
    if (e.path().extension() == ".yaml") ++files;
  EXPECT_EQ(oks, files) << r.output;
  EXPECT_GE(files, 6u);
  for (const char* name : {"thesis-5.1.1-dynamic-cnmpc", "thesis-5.1.2-dynamic-dnmpc", "thesis-5.2.1-kinematic-cnmpc",
                           "thesis-5.2.2-kinematic-dnmpc", "thesis-6.3.1-experiment-cnmpc", "thesis-6.3.2-experiment-dnmpc"})
    EXPECT_NE(r.output.find(std::string("OK ") + kSource + "/scenarios/" + name + ".yaml"), std::string::npos) << name;
}

TEST(CoopValidate, EveryBadFileExitsTwoNamingTheKey) {
  std::ifstream in(kSource + "/tests/data/bad/expected.tsv");
  std::string line;
  int rows = 0;
  while (std::getline(in, line)) {
    const auto tab = line.find('\t');
    const std::string file = line.substr(0, tab), expected = line.substr(tab + 1);
    SCOPED_TRACE(file);
    const Result r = run("validate '" + kSource + "/tests/data/bad/" + file + "'");
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_NE(r.output.find(expected), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("OK "), std::string::npos);
    ++rows;
  }
  EXPECT_GE(rows, 20);
}

TEST(CoopValidate, OneBadFileAmongGoodOnesFailsTheWhole) {
  const Result r = run("validate " + kSource + "/scenarios/thesis-5.2.2-kinematic-dnmpc.yaml " + kSource +
                       "/tests/data/bad/duplicate-id.yaml");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("OK "), std::string::npos);
}

TEST(CoopValidate, NoFilesIsAUsageError) {
  const Result r = run("validate");
  EXPECT_EQ(r.exit_code, 2);
}

// Found by tests/fuzz: yaml-cpp 0.7's parser never returns on some malformed files (an unclosed '[' and a
// lone ',' lines later). The parse is bounded: refused (exit 2) with the reason, in about 5 s, not a hang.
TEST(CoopValidate, AFileTheYamlParserLoopsOnIsRefusedNotAHang) {
  const Result r = run("validate " + kSource + "/tests/data/yaml-parser-loop.yaml");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("malformed YAML: the parser did not finish within 5 s"), std::string::npos) << r.output;
}
