// SPDX-License-Identifier: Apache-2.0
#pragma once
// Ending a run by a signal without losing it: the first SIGINT or SIGTERM sets a flag the session
// reads at each I/O instant (SessionConfig::interrupt); the run ends there with its trace and
// summary written. The handlers reset to the default action once one signal arrived, so a second
// signal ends the process at once.

#include <csignal>
#include <string>

namespace hehpa::hil {

/// "signal 2 (Interrupt)": how messages name a signal.
std::string SignalName(int signal);

/// Installs the SIGINT and SIGTERM handlers (sigaction, SA_RESETHAND) and returns the flag they set
/// to the signal's number. Throws emulator::SetupError if sigaction fails.
const volatile std::sig_atomic_t* InstallInterruptHandlers();

/// 128 + the signal: the exit status a shell reports for a process a signal ended (130, 143).
inline int InterruptedExitCode(int signal) { return 128 + signal; }

}  // namespace hehpa::hil
