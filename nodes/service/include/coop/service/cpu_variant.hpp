#pragma once
// A program built once more for a newer CPU (docs/deploy.md, "CPU variants"): the packages carry each solver
// program for the baseline CPU in bin/ and, where COOP_CPU_VARIANTS names one, again for that CPU in
// libexec/coop/<variant>/ (x86-64-v3: AVX2 + FMA). A baseline program's first act is `exec_cpu_variant`: it
// re-executes the variant of itself when this CPU runs it and the file is there, else it goes on (every machine
// runs the baseline program; none is handed code it cannot run). COOP_CPU_VARIANT=baseline keeps the baseline,
// =<variant> asks for one (an error when the CPU or the file lacks it), =auto or unset picks the newest the CPU runs.
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace coop::service {

/// "baseline", or the variant this program was built for.
const char* cpu_variant();

/// The variants this build made, newest first (none in a variant, a cross or a sanitizer build).
std::vector<std::string> built_cpu_variants();

/// Whether this CPU runs code built for `variant` (false for a name this build does not know).
bool cpu_runs(const std::string& variant);

/// What a baseline program does with COOP_CPU_VARIANT: the variant to run, or nullopt to stay the baseline.
/// Throws coop::Error naming the setting when it asks for a variant this build has not, the CPU cannot run or
/// whose file is missing.
std::optional<std::string> choose_cpu_variant(const char* setting, const std::vector<std::string>& built,
                                              const std::function<bool(const std::string&)>& cpu_runs_variant,
                                              const std::function<bool(const std::string&)>& file_exists);

/// Where a program's variant lives: <dir of program>/../libexec/coop/<variant>/<its name>.
std::string cpu_variant_path(const std::string& program, const std::string& variant);

/// The directory of the program as started: bin/ for the variant it re-executed too (it finds its siblings and
/// share/ from there).
std::string program_dir();

/// At the top of main(): replaces the process with this program's variant when chosen (same arguments and
/// environment, the same process id: a systemd unit's main process stays itself). Returns when staying the
/// baseline. Exits with status 2 and a message naming COOP_CPU_VARIANT when the setting cannot be met.
void exec_cpu_variant(char** argv);

}  // namespace coop::service
