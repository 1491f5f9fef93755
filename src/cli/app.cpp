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

void AddHelperLaunchers(CLI::App& app) {
  // Only listed by --help: HelperCall sends every call of theirs on before parsing.
  for (const HelperCommand& h : kHelperCommands)
    app.add_subcommand(h.subcommand, h.description)->allow_extras();
}

const HelperCommand* HelperCall(int argc, char** argv) {
  // The subcommand is the first argument that is not an option (hydtune has no top-level
  // option that takes a value).
  for (int i = 1; i < argc; ++i) {
    if (argv[i][0] == '-') continue;
    for (const HelperCommand& h : kHelperCommands)
      if (std::strcmp(argv[i], h.subcommand) == 0) return &h;
    return nullptr;
  }
  return nullptr;
}

int LaunchHelper(const HelperCommand& helper, char** argv) {
  char self[4096];
  const ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
  std::string path;
  if (n > 0) {
    self[n] = '\0';
    path = self;
    path = path.substr(0, path.find_last_of('/') + 1) + helper.executable;
    // argv[0] stays as typed, so usage lines and messages read `hydtune <subcommand>`.
    execv(path.c_str(), argv);
  }
  std::fprintf(stderr,
               "hydtune: error: `%s` runs %s from the directory of this executable (%s), which "
               "could not be started: %s; build the target %s or reinstall\n",
               helper.subcommand, helper.executable, path.empty() ? "unknown" : path.c_str(),
               std::strerror(errno), helper.executable);
  return 1;
}

}  // namespace hydtune::cli
