// The CPU variants as a user meets them: `coop --version` names the build that runs, COOP_CPU_VARIANT picks one
// or is refused, and a variant's closed loop is the baseline's up to rounding (its FMA and AVX kernels).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "coop/service/cpu_variant.hpp"
#include "../scratch_dir.hpp"
#include "run_coop.hpp"

namespace {

coop_test::CommandResult run_with(const std::string& setting, const std::string& args) {
  return coop_test::run_coop_raw("COOP_CPU_VARIANT=" + setting + " " + COOP_BINARY + " " + args);
}

std::vector<std::vector<std::string>> read_csv(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> row;
    std::stringstream cells(line);
    for (std::string cell; std::getline(cells, cell, ',');) row.push_back(cell);
    rows.push_back(row);
  }
  return rows;
}

// the variant this build made and this CPU runs, or "" (the tests that need one are skipped, saying why)
std::string runnable_variant() {
  for (const auto& v : coop::service::built_cpu_variants())
    if (coop::service::cpu_runs(v)) return v;
  return "";
}

}  // namespace

TEST(CpuVariant, VersionNamesTheBaselineWhenAskedFor) {
  const auto r = run_with("baseline", "--version");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.rfind("coop ", 0), 0u) << r.output;
  EXPECT_NE(r.output.find(" (baseline build)\n"), std::string::npos) << r.output;
}

TEST(CpuVariant, AnUnknownSettingExitsTwoNamingIt) {
  const auto r = run_with("i486", "--version");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("COOP_CPU_VARIANT=i486: this build has no such CPU variant"), std::string::npos) << r.output;
}

TEST(CpuVariant, TheVariantThisCpuRunsIsTheOneThatRuns) {
  const std::string variant = runnable_variant();
  if (variant.empty()) GTEST_SKIP() << "this build made no CPU variant this CPU runs";
  for (const std::string& setting : std::vector<std::string>{"auto", variant}) {
    const auto r = run_with(setting, "--version");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find(" (" + variant + " build)\n"), std::string::npos) << setting << ": " << r.output;
  }
}

TEST(CpuVariant, TheVariantsClosedLoopIsTheBaselinesUpToRounding) {
  const std::string variant = runnable_variant();
  if (variant.empty()) GTEST_SKIP() << "this build made no CPU variant this CPU runs";
  const std::filesystem::path dir = coop_test::scratch_dir("cpu-variant");
  const std::string scenario = std::string(COOP_SOURCE_DIR) + "/scenarios/thesis-5.2.2-kinematic-dnmpc.yaml";
  for (const std::string& setting : std::vector<std::string>{"baseline", variant}) {
    const auto r = run_with(setting, "run --transport inproc --no-report -q --out " + (dir / setting).string() + " " + scenario);
    ASSERT_EQ(r.exit_code, 0) << setting << ": " << r.output;
  }
  const auto a = read_csv((dir / "baseline" / "trajectory.csv").string());
  const auto b = read_csv((dir / variant / "trajectory.csv").string());
  ASSERT_EQ(a.size(), 202u);  // the header and 201 samples
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a[0], b[0]);
  double largest = 0.0;
  for (std::size_t i = 1; i < a.size(); ++i) {
    ASSERT_EQ(a[i].size(), b[i].size());
    for (std::size_t j = 1; j < a[i].size(); ++j) {
      const std::string& name = a[0][j];
      if (name.size() > 3 && (name.rfind("_ms") == name.size() - 3 || name.find("_iterations") != std::string::npos))
        continue;  // the solvers' timing and work
      char* end_a = nullptr;
      char* end_b = nullptr;
      const double x = std::strtod(a[i][j].c_str(), &end_a);
      const double y = std::strtod(b[i][j].c_str(), &end_b);
      if (*end_a != '\0' || *end_b != '\0' || a[i][j].empty()) {
        EXPECT_EQ(a[i][j], b[i][j]) << name << " at sample " << i;  // a status, a solver's name
        continue;
      }
      largest = std::max(largest, std::abs(x - y));
    }
  }
  // measured 3.4e-11 (docs/deploy.md); a variant whose objects disagree with the baseline's on a layout or an
  // allocation crashes or runs another loop
  EXPECT_LT(largest, 1e-6);
  std::filesystem::remove_all(dir);
}
