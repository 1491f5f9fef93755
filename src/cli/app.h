// The one place that parses the command line and catches: InputError -> exit 2,
// NumericalError -> exit 3. Shared by `hydtune` and `hydtune-identify`.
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

// `hydtune identify ...` runs `hydtune-identify` from the directory of this executable with the
// same arguments: identification links Ceres and its sparse and dense linear algebra, whose
// loading would cost every other subcommand about 8 ms of its start (README "Speed"). Registers
// the page for --help; Launch replaces the process and returns only on failure.
void AddIdentifyLauncher(CLI::App& app);
bool IsIdentifyCall(int argc, char** argv);
int LaunchIdentify(char** argv);

}  // namespace hydtune::cli
