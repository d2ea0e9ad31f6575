// SPDX-License-Identifier: Apache-2.0
#pragma once
// What built this binary: the version, the source commit and the build type, for --version and for
// the `tool` block every summary, results line, campaign file and report carries, so that a result
// can be traced to the build that made it. Generated at build time (cmake/HehpaBuildInfo.cmake).

#include <string>
#include <string_view>

namespace hehpa::emulator {

struct BuildInfo {
  std::string_view version;     ///< the project's, e.g. "0.2.0"
  std::string_view commit;      ///< git's short hash, "-dirty" with uncommitted changes; "unknown" outside git
  std::string_view build_type;  ///< CMake's: Release, RelWithDebInfo, ...
};

const BuildInfo& Build();

/// "hehpa-emu 0.2.0 (commit 0123456789ab, Release)": what --version prints.
inline std::string VersionLine(std::string_view program) {
  const BuildInfo& b = Build();
  return std::string(program) + " " + std::string(b.version) + " (commit " + std::string(b.commit) + ", " +
         std::string(b.build_type) + ")";
}

}  // namespace hehpa::emulator
