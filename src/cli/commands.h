// One function per subcommand: each registers its flags and returns the action to run.
#pragma once

#include <functional>

#include <CLI/CLI.hpp>

namespace hydtune::cli {

using Action = std::function<int()>;
Action AddSimulate(CLI::App& app);
Action AddOptimize(CLI::App& app);
Action AddIdentify(CLI::App& app);
Action AddCheck(CLI::App& app);
Action AddAnalyze(CLI::App& app);

}  // namespace hydtune::cli
