// SIGINT for long runs (optimize, identify): the first SIGINT sets a flag the library polls;
// a second one kills (SA_RESETHAND).
#pragma once

#include <atomic>

namespace hydtune::cli {

const std::atomic<bool>* InstallSigintFlag();
void RestoreSigint();
bool SigintReceived();

}  // namespace hydtune::cli
