#include "cli/interrupt.h"

#include <signal.h>

namespace hydtune::cli {
namespace {
std::atomic<bool> g_interrupt{false};
extern "C" void HydtuneOnSigint(int) { g_interrupt.store(true); }
}  // namespace

const std::atomic<bool>* InstallSigintFlag() {
  struct sigaction sa {};
  sa.sa_handler = HydtuneOnSigint;
  sa.sa_flags = SA_RESETHAND;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  return &g_interrupt;
}

void RestoreSigint() { signal(SIGINT, SIG_DFL); }

bool SigintReceived() { return g_interrupt.load(); }

}  // namespace hydtune::cli
