// SPDX-License-Identifier: Apache-2.0
#include "hehpa/hil/interrupt.h"

#include <cerrno>
#include <cstring>

#include "hehpa/emulator/errors.h"

namespace hehpa::hil {
namespace {

volatile std::sig_atomic_t g_interrupt = 0;

extern "C" void OnInterrupt(int signal) { g_interrupt = signal; }

}  // namespace

std::string SignalName(int signal) {
  const char* name = strsignal(signal);
  return "signal " + std::to_string(signal) + (name != nullptr ? std::string(" (") + name + ")" : "");
}

const volatile std::sig_atomic_t* InstallInterruptHandlers() {
  struct sigaction action = {};
  action.sa_handler = OnInterrupt;
  action.sa_flags = SA_RESETHAND;  // the second signal: the default action, at once
  sigemptyset(&action.sa_mask);
  for (const int signal : {SIGINT, SIGTERM}) {
    if (sigaction(signal, &action, nullptr) != 0) {
      throw emulator::SetupError(std::string("sigaction: ") + std::strerror(errno));
    }
  }
  return &g_interrupt;
}

}  // namespace hehpa::hil
