#include "cli/app.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include "core/errors.h"

namespace hydtune::cli {

void ConfigureApp(CLI::App& app) {
  app.set_version_flag("--version", std::string("hydtune ") + HYDTUNE_VERSION);
  app.require_subcommand(1);
}

int RunApp(CLI::App& app, int argc, char** argv,
           const std::vector<std::pair<std::string, Action>>& actions) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitInputError;
  }
  try {
    for (const auto& [name, action] : actions)
      if (app.got_subcommand(name)) return action();
    return kExitInputError;
  } catch (const InputError& e) {
    std::fprintf(stderr, "hydtune: error: %s\n", e.what());
    return kExitInputError;
  } catch (const Interrupted& e) {
    std::fprintf(stderr, "hydtune: %s\n", e.what());
    return kExitInterrupted;
  } catch (const NumericalError& e) {
    std::fprintf(stderr, "hydtune: numerical failure: %s\n", e.what());
    return kExitNumericalError;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "hydtune: error: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hydtune: internal error: %s\n", e.what());
    return 1;
  }
}

void AddIdentifyLauncher(CLI::App& app) {
  // Only listed by --help: IsIdentifyCall sends every `identify` call on before parsing.
  app.add_subcommand("identify", kIdentifyDescription)->allow_extras();
}

bool IsIdentifyCall(int argc, char** argv) {
  // The subcommand is the first argument that is not an option (hydtune has no top-level
  // option that takes a value).
  for (int i = 1; i < argc; ++i)
    if (argv[i][0] != '-') return std::strcmp(argv[i], "identify") == 0;
  return false;
}

int LaunchIdentify(char** argv) {
  char self[4096];
  const ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
  std::string path;
  if (n > 0) {
    self[n] = '\0';
    path = self;
    path = path.substr(0, path.find_last_of('/') + 1) + "hydtune-identify";
    // argv[0] stays as typed, so usage lines and messages read `hydtune identify`.
    execv(path.c_str(), argv);
  }
  std::fprintf(stderr,
               "hydtune: error: `identify` runs hydtune-identify from the directory of this "
               "executable (%s), which could not be started: %s; build the target "
               "hydtune-identify or reinstall\n",
               path.empty() ? "unknown" : path.c_str(), std::strerror(errno));
  return 1;
}

}  // namespace hydtune::cli
