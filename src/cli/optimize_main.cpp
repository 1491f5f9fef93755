// hydtune-optimize: `hydtune optimize` and `hydtune excite` (both search with NLopt), which
// hydtune runs with its own arguments (cli/app.h). Run directly, it takes the same command line:
// `hydtune-optimize optimize ...`.
#include "cli/app.h"

int main(int argc, char** argv) {
  using namespace hydtune::cli;
  CLI::App app{kAppDescription};
  ConfigureApp(app);
  Action optimize = AddOptimize(app);
  Action excite = AddExcite(app);
  return RunApp(app, argc, argv, {{"optimize", optimize}, {"excite", excite}});
}
