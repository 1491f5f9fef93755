// hydtune: model-based design and tuning of electro-hydraulic servo systems.
// `identify` is a separate executable (cli/app.h); every other subcommand runs here.
#include "cli/app.h"

int main(int argc, char** argv) {
  using namespace hydtune::cli;
  if (IsIdentifyCall(argc, argv)) return LaunchIdentify(argv);
  CLI::App app{kAppDescription};
  ConfigureApp(app);
  Action simulate = AddSimulate(app);
  Action optimize = AddOptimize(app);
  AddIdentifyLauncher(app);
  Action check = AddCheck(app);
  Action analyze = AddAnalyze(app);
  return RunApp(app, argc, argv,
                {{"simulate", simulate}, {"optimize", optimize}, {"check", check},
                 {"analyze", analyze}});
}
