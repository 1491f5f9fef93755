// hydtune-identify: `hydtune identify`, which hydtune runs with its own arguments
// (cli/app.h). Run directly, it takes the same command line: `hydtune-identify identify ...`.
#include "cli/app.h"

int main(int argc, char** argv) {
  using namespace hydtune::cli;
  CLI::App app{kAppDescription};
  ConfigureApp(app);
  Action identify = AddIdentify(app);
  return RunApp(app, argc, argv, {{"identify", identify}});
}
