// SPDX-License-Identifier: Apache-2.0
#pragma once
// The exit codes of hehpa-emu and hehpa-ctrl, in one place (README "Exit codes").

namespace hehpa::apps {

inline constexpr int kExitSuccess = 0;
inline constexpr int kExitOtherError = 1;       ///< a plot that could not be drawn, a write error
inline constexpr int kExitUsageError = 2;       ///< a bad flag, parameter, profile or data file: nothing was run
inline constexpr int kExitSolverFailure = 3;    ///< CVODE failed; the outputs up to it are written
inline constexpr int kExitRealtimeOverrun = 4;  ///< a step missed its deadline with --on-overrun halt
inline constexpr int kExitBusPeer = 5;          ///< the bus peer never started the run or stopped answering
/// campaign, merge: some runs did not pass (or have no result); sim, run: the scenario's acceptance
/// criteria failed
inline constexpr int kExitCampaignFailures = 6;

}  // namespace hehpa::apps
