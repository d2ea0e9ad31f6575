#pragma once
// The hehpa-emu command line. Exit codes: 0 success, 2 usage or configuration error, 3 solver
// failure, 1 anything else.

namespace hehpa {

inline constexpr int kExitSuccess = 0;
inline constexpr int kExitOtherError = 1;
inline constexpr int kExitUsageError = 2;
inline constexpr int kExitSolverFailure = 3;

int RunHehpaEmu(int argc, char** argv);

}  // namespace hehpa
