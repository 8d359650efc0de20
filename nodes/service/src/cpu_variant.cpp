#include "coop/service/cpu_variant.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "coop/core/error.hpp"
#include "coop/core/names.hpp"

namespace coop::service {

namespace {
constexpr const char* kSetting = "COOP_CPU_VARIANT";
constexpr const char* kProgramDir = "COOP_PROGRAM_DIR";  // set for a variant by the baseline that re-executed it
}  // namespace

const char* cpu_variant() {
#ifdef COOP_CPU_VARIANT
  return COOP_CPU_VARIANT;
#else
  return "baseline";
#endif
}

std::vector<std::string> built_cpu_variants() {
  std::vector<std::string> variants;
#if defined(COOP_BUILT_CPU_VARIANTS) && !defined(COOP_CPU_VARIANT)
  std::istringstream list(COOP_BUILT_CPU_VARIANTS);
  for (std::string v; list >> v;) variants.insert(variants.begin(), v);  // CMake lists them oldest first
#endif
  return variants;
}

bool cpu_runs(const std::string& variant) {
#if defined(__x86_64__) && defined(__GNUC__)
  __builtin_cpu_init();
  if (variant == "x86-64-v2") return __builtin_cpu_supports("x86-64-v2");
  if (variant == "x86-64-v3") return __builtin_cpu_supports("x86-64-v3");
  if (variant == "x86-64-v4") return __builtin_cpu_supports("x86-64-v4");
#endif
  (void)variant;
  return false;
}

std::optional<std::string> choose_cpu_variant(const char* setting, const std::vector<std::string>& built,
                                              const std::function<bool(const std::string&)>& cpu_runs_variant,
                                              const std::function<bool(const std::string&)>& file_exists) {
  const std::string wanted = setting == nullptr ? "auto" : setting;
  if (wanted == "baseline") return std::nullopt;
  if (wanted == "auto" || wanted.empty()) {
    for (const auto& v : built)
      if (cpu_runs_variant(v) && file_exists(v)) return v;
    return std::nullopt;
  }
  const auto refused = [&wanted](const std::string& why) { return Error(std::string(kSetting) + "=" + wanted + ": " + why); };
  std::string names = "baseline, auto";
  bool known = false;
  for (const auto& v : built) {
    names += ", " + v;
    known = known || v == wanted;
  }
  if (!known) throw refused("this build has no such CPU variant (it has " + names + ")");
  if (!cpu_runs_variant(wanted)) throw refused("this CPU cannot run it");
  if (!file_exists(wanted)) throw refused("the program's variant is not installed");
  return wanted;
}

std::string cpu_variant_path(const std::string& program, const std::string& variant) {
  const std::filesystem::path p(program);
  return (p.parent_path() / ".." / "libexec" / "coop" / variant / p.filename()).lexically_normal().string();
}

std::string program_dir() {
#ifdef COOP_CPU_VARIANT
  if (const char* dir = std::getenv(kProgramDir); dir != nullptr && *dir != '\0') return dir;
#endif
  return std::filesystem::canonical("/proc/self/exe").parent_path().string();  // throws, naming the path, without /proc
}

void exec_cpu_variant(char** argv) {
  if (std::string(cpu_variant()) != "baseline") return;  // a variant re-executes nothing
  // the setting is checked in every baseline program, also in a build that made no variant (a wrong setting is
  // an error there too, not a silent baseline)
  std::error_code ec;
  const auto exe = std::filesystem::canonical("/proc/self/exe", ec);  // no /proc: no variant's file is found
  const auto file_exists = [&](const std::string& v) {
    return !ec && access(cpu_variant_path(exe.string(), v).c_str(), X_OK) == 0;
  };
  const std::string name = ec ? std::string("coop") : exe.filename().string();
  std::optional<std::string> variant;
  try {
    variant = choose_cpu_variant(std::getenv(kSetting), built_cpu_variants(), cpu_runs, file_exists);
  } catch (const Error& e) {
    std::fprintf(stderr, "%s: %s\n", name.c_str(), e.what());
    std::exit(code(ExitCode::bad_input));
  }
  if (!variant) return;
  const std::string path = cpu_variant_path(exe.string(), *variant);
  if (path == exe.string()) return;  // a variant installed as its own baseline: nothing to re-execute
  setenv(kProgramDir, exe.parent_path().c_str(), 1);
  execv(path.c_str(), argv);
  // only on failure: say so and stay the baseline, which computes the same
  std::fprintf(stderr, "%s: cannot run %s (%s); running the baseline build\n", name.c_str(), path.c_str(),
               std::strerror(errno));
}

}  // namespace coop::service
