// hydtune: model-based design and tuning of electro-hydraulic servo systems.
// `identify` and `optimize` are executables of their own (cli/app.h); the rest run here.
#include "cli/app.h"

int main(int argc, char** argv) {
  using namespace hydtune::cli;
  if (const HelperCommand* helper = HelperCall(argc, argv)) return LaunchHelper(*helper, argv);
  CLI::App app{kAppDescription};
  ConfigureApp(app);
  Action simulate = AddSimulate(app);
  AddHelperLaunchers(app);
  Action check = AddCheck(app);
  Action analyze = AddAnalyze(app);
  return RunApp(app, argc, argv, {{"simulate", simulate}, {"check", check}, {"analyze", analyze}});
}
