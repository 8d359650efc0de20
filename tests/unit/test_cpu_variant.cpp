// Which build of a program a CPU runs (coop/service/cpu_variant.hpp): the choice on fake CPUs and files.
#include <gtest/gtest.h>

#include <set>

#include "coop/core/error.hpp"
#include "coop/service/cpu_variant.hpp"

namespace {

using coop::service::choose_cpu_variant;

const std::vector<std::string> kBuilt = {"x86-64-v4", "x86-64-v3"};  // newest first
auto cpu(std::set<std::string> runs) {
  return [runs](const std::string& v) { return runs.count(v) > 0; };
}
const auto kEveryFile = [](const std::string&) { return true; };

std::string error_of(const char* setting, const std::set<std::string>& runs,
                     const std::function<bool(const std::string&)>& files) {
  try {
    choose_cpu_variant(setting, kBuilt, cpu(runs), files);
  } catch (const coop::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(CpuVariant, UnsetOrAutoTakesTheNewestTheCpuRunsWhoseFileIsThere) {
  EXPECT_EQ(choose_cpu_variant(nullptr, kBuilt, cpu({"x86-64-v3", "x86-64-v4"}), kEveryFile), "x86-64-v4");
  EXPECT_EQ(choose_cpu_variant("auto", kBuilt, cpu({"x86-64-v3"}), kEveryFile), "x86-64-v3");
  EXPECT_EQ(choose_cpu_variant("", kBuilt, cpu({"x86-64-v3"}), kEveryFile), "x86-64-v3");
  // the newest's file missing (a package without it): the next
  EXPECT_EQ(choose_cpu_variant(nullptr, kBuilt, cpu({"x86-64-v3", "x86-64-v4"}),
                               [](const std::string& v) { return v == "x86-64-v3"; }),
            "x86-64-v3");
}

TEST(CpuVariant, ABaselineCpuOrABuildWithoutVariantsStaysTheBaseline) {
  EXPECT_EQ(choose_cpu_variant(nullptr, kBuilt, cpu({}), kEveryFile), std::nullopt);
  EXPECT_EQ(choose_cpu_variant(nullptr, {}, cpu({"x86-64-v3"}), kEveryFile), std::nullopt);
  EXPECT_EQ(choose_cpu_variant(nullptr, kBuilt, cpu({"x86-64-v3"}), [](const std::string&) { return false; }),
            std::nullopt);
  EXPECT_EQ(choose_cpu_variant("baseline", kBuilt, cpu({"x86-64-v3", "x86-64-v4"}), kEveryFile), std::nullopt);
}

TEST(CpuVariant, AVariantAskedForIsTakenOrRefusedSayingWhy) {
  EXPECT_EQ(choose_cpu_variant("x86-64-v3", kBuilt, cpu({"x86-64-v3", "x86-64-v4"}), kEveryFile), "x86-64-v3");
  EXPECT_EQ(error_of("x86-64-v2", {"x86-64-v3"}, kEveryFile),
            "COOP_CPU_VARIANT=x86-64-v2: this build has no such CPU variant (it has baseline, auto, x86-64-v4, x86-64-v3)");
  EXPECT_EQ(error_of("x86-64-v4", {"x86-64-v3"}, kEveryFile), "COOP_CPU_VARIANT=x86-64-v4: this CPU cannot run it");
  // a build that made none (a sanitizer or cross build) refuses a variant asked for too
  try {
    choose_cpu_variant("x86-64-v3", {}, cpu({"x86-64-v3"}), kEveryFile);
    ADD_FAILURE() << "a build without variants took COOP_CPU_VARIANT=x86-64-v3";
  } catch (const coop::Error& e) {
    EXPECT_STREQ(e.what(), "COOP_CPU_VARIANT=x86-64-v3: this build has no such CPU variant (it has baseline, auto)");
  }
  EXPECT_EQ(error_of("x86-64-v3", {"x86-64-v3"}, [](const std::string&) { return false; }),
            "COOP_CPU_VARIANT=x86-64-v3: the program's variant is not installed");
}

TEST(CpuVariant, AVariantLivesInLibexecBesideTheProgramsBinDirectory) {
  EXPECT_EQ(coop::service::cpu_variant_path("/usr/bin/coop-agent", "x86-64-v3"), "/usr/libexec/coop/x86-64-v3/coop-agent");
  EXPECT_EQ(coop::service::cpu_variant_path("/w/build/bench/bench_ocp", "x86-64-v3"), "/w/build/libexec/coop/x86-64-v3/bench_ocp");
}

TEST(CpuVariant, ThisCpuRunsNoVariantThisBuildDoesNotKnow) {
  EXPECT_FALSE(coop::service::cpu_runs("pentium"));
  EXPECT_FALSE(coop::service::cpu_runs(""));
}
