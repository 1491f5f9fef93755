// hydtune: model-based design and tuning of electro-hydraulic servo systems.
// main() is the only place that catches: InputError -> exit 2, NumericalError -> exit 3.
#include <cstdio>
#include <exception>

#include "cli/commands.h"
#include "core/errors.h"

int main(int argc, char** argv) {
  CLI::App app{"hydtune " HYDTUNE_VERSION
               ": model-based design and tuning of electro-hydraulic servo systems"};
  app.set_version_flag("--version", std::string("hydtune ") + HYDTUNE_VERSION);
  app.require_subcommand(1);
  hydtune::cli::Action simulate = hydtune::cli::AddSimulate(app);
  hydtune::cli::Action optimize = hydtune::cli::AddOptimize(app);
  hydtune::cli::Action identify = hydtune::cli::AddIdentify(app);
  hydtune::cli::Action check = hydtune::cli::AddCheck(app);
  hydtune::cli::Action analyze = hydtune::cli::AddAnalyze(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return hydtune::kExitInputError;
  }
  try {
    if (app.got_subcommand("simulate")) return simulate();
    if (app.got_subcommand("optimize")) return optimize();
    if (app.got_subcommand("identify")) return identify();
    if (app.got_subcommand("check")) return check();
    if (app.got_subcommand("analyze")) return analyze();
    return hydtune::kExitInputError;
  } catch (const hydtune::InputError& e) {
    std::fprintf(stderr, "hydtune: error: %s\n", e.what());
    return hydtune::kExitInputError;
  } catch (const hydtune::Interrupted& e) {
    std::fprintf(stderr, "hydtune: %s\n", e.what());
    return hydtune::kExitInterrupted;
  } catch (const hydtune::NumericalError& e) {
    std::fprintf(stderr, "hydtune: numerical failure: %s\n", e.what());
    return hydtune::kExitNumericalError;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "hydtune: error: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hydtune: internal error: %s\n", e.what());
    return 1;
  }
}
