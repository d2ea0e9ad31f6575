// SPDX-License-Identifier: Apache-2.0
#include "hehpa/hil/live.h"

#include <cstdio>
#include <random>
#include <utility>

#include "hehpa/emulator/errors.h"

namespace hehpa::hil {
namespace {

LiveViewFactory& Factory() {
  static LiveViewFactory factory;
  return factory;
}

}  // namespace

void RegisterLiveView(LiveViewFactory factory) { Factory() = std::move(factory); }

std::unique_ptr<LiveView> OpenLiveView(const LiveOptions& options) {
  if (!Factory()) throw emulator::ConfigError("--live: this build has no live view (configured with HEHPA_LIVE=OFF)");
  return Factory()(options);
}

std::string NewLiveToken() {
  std::random_device random("/dev/urandom");
  std::string token;
  for (int i = 0; i < 4; ++i) {
    char hex[9];
    std::snprintf(hex, sizeof hex, "%08x", static_cast<unsigned>(random()));
    token += hex;
  }
  return token;
}

}  // namespace hehpa::hil
