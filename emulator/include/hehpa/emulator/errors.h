// SPDX-License-Identifier: Apache-2.0
#pragma once
// Exception family for setup errors (configuration, files, solver construction). The hot path
// (integrator steps, controller steps) reports status codes instead of throwing.

#include <stdexcept>
#include <string>

namespace hehpa::emulator {

/// Base of every error raised while setting a run up. The command lines map a ConfigError to exit
/// code 2 (nothing was run), a hil::BusPeerError to 5, and any other SetupError to 1.
class SetupError : public std::runtime_error {
 public:
  explicit SetupError(const std::string& message) : std::runtime_error(message) {}
};

/// A parameter, profile, CLI value or data file is invalid. The message names the field (or file)
/// and the offending value.
class ConfigError : public SetupError {
 public:
  explicit ConfigError(const std::string& message) : SetupError(message) {}
};

/// SUNDIALS could not be set up (memory, linear solver). Failures during integration are reported
/// as status codes by PlantIntegrator::AdvanceTo instead.
class SolverSetupError : public SetupError {
 public:
  explicit SolverSetupError(const std::string& message) : SetupError(message) {}
};

}  // namespace hehpa::emulator
