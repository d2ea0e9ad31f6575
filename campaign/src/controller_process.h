// SPDX-License-Identifier: Apache-2.0
#pragma once
// The user's controller as a child process of a campaign run: started from a shell command line in
// its own process group, stdout and stderr into the run's directory, stopped at the run's end (a
// polite SIGTERM to the group, then SIGKILL), and described as the verdict needs it.

#include <sys/types.h>

#include <map>
#include <string>

#include "hehpa/hil/interrupt.h"

namespace hehpa::campaign {

using hil::SignalName;

/// `text` with every {name} of `values` replaced; throws ConfigError naming an unknown {name}.
std::string SubstitutePlaceholders(const std::string& text, const std::map<std::string, std::string>& values,
                                   const std::string& what);

/// Throws ConfigError when the program `command` starts (its first word, past VAR=value and exec) is
/// neither an executable file (a path with a '/') nor on PATH: "command not found" is a setup error,
/// named before any run. A command line that opens with shell syntax is not checked.
void CheckCommandExists(const std::string& command, const std::string& what);

class ControllerProcess {
 public:
  /// Starts `/bin/sh -c command` in `dir` (controller.stdout, controller.stderr there). Throws
  /// SetupError when it cannot be started.
  ControllerProcess(const std::string& command, const std::string& dir);
  ~ControllerProcess();  ///< stops it if still running
  ControllerProcess(const ControllerProcess&) = delete;
  ControllerProcess& operator=(const ControllerProcess&) = delete;

  /// True once the process has ended (reaped here; later calls keep the first status).
  bool Exited();
  /// Exited(), waiting up to `seconds` for it.
  bool WaitForExit(double seconds);
  /// Waits up to `grace_s` for it to end by itself, then ends its process group (SIGTERM, 1 s, SIGKILL).
  void Stop(double grace_s);
  /// "exit status N" or "signal N (Name)"; "running" before it ended.
  std::string ExitDescription() const;
  /// Ended by a signal or with a non-zero status.
  bool Failed() const;
  /// The last `lines` lines of its stderr.
  std::string StderrTail(int lines) const;

 private:
  pid_t pid_ = -1;
  bool exited_ = false;
  int status_ = 0;
  std::string stderr_path_;
};

}  // namespace hehpa::campaign
