// The one place that parses the command line and catches: InputError -> exit 2,
// NumericalError -> exit 3. Shared by `hydtune`, `hydtune-identify` and `hydtune-optimize`.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "cli/commands.h"

namespace hydtune::cli {

// The top-level app's description, version flag and one required subcommand, the same in both
// executables.
inline constexpr const char* kAppDescription =
    "hydtune " HYDTUNE_VERSION ": model-based design and tuning of electro-hydraulic servo systems";
void ConfigureApp(CLI::App& app);

// Parses argv and runs the action of the subcommand given; returns the process exit code.
int RunApp(CLI::App& app, int argc, char** argv,
           const std::vector<std::pair<std::string, Action>>& actions);

// Subcommands that run an executable of their own, found in the directory of `hydtune`, with
// the same arguments (as git runs its subcommands): `identify` runs hydtune-identify, which
// links Ceres and its sparse and dense linear algebra (loading them cost every other subcommand
// about 8 ms of its start); `optimize` runs hydtune-optimize, the one user of NLopt (0.5 ms).
struct HelperCommand {
  const char* subcommand;
  const char* executable;
  const char* description;
};
inline constexpr HelperCommand kHelperCommands[] = {
    {"identify", "hydtune-identify", kIdentifyDescription},
    {"optimize", "hydtune-optimize", kOptimizeDescription},
    {"excite", "hydtune-optimize", kExciteDescription},  // NLopt too
};
// Registers their pages for --help.
void AddHelperLaunchers(CLI::App& app);
// The helper the command line calls, or nullptr.
const HelperCommand* HelperCall(int argc, char** argv);
// Replaces the process with the helper; returns (exit code 1) only on failure.
int LaunchHelper(const HelperCommand& helper, char** argv);

}  // namespace hydtune::cli
