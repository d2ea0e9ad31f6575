#pragma once
// The command lines of hehpa-emu and hehpa-ctrl. Exit codes: 0 success, 2 usage or configuration
// error, 3 solver failure, 4 real-time deadline missed (--on-overrun halt), 5 the bus peer never
// started the run or stopped answering, 1 anything else.

namespace hehpa {

inline constexpr int kExitSuccess = 0;
inline constexpr int kExitOtherError = 1;
inline constexpr int kExitUsageError = 2;
inline constexpr int kExitSolverFailure = 3;
inline constexpr int kExitRealtimeOverrun = 4;
inline constexpr int kExitBusPeer = 5;

int RunHehpaEmu(int argc, char** argv);
int RunHehpaCtrl(int argc, char** argv);

}  // namespace hehpa
