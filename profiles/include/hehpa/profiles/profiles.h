// SPDX-License-Identifier: Apache-2.0
#pragma once
// Acceleration reference profiles, the composite disturbance, and recorded valve inputs (spec
// section 3). Each reference profile gives a_T and its exact integrals v_T, x_T from (v0, x0).

#include <istream>
#include <memory>
#include <string>
#include <vector>

#include "hehpa/emulator/parameters.h"
#include "hehpa/profiles/parameters.h"
#include "hehpa/emulator/plant_integrator.h"
#include "hehpa/emulator/signals.h"
#include "hehpa/emulator/waveforms.h"

namespace hehpa::profiles {

class AccelerationProfile {
 public:
  virtual ~AccelerationProfile() = default;
  virtual emulator::ReferenceSample At(double t) const = 0;
};

/// a_T = sin_A0 + sin_A1 sin(2 pi sin_f t).
class SinusoidProfile final : public AccelerationProfile {
 public:
  explicit SinusoidProfile(const ScenarioParameters& s) : s_(s) {}
  emulator::ReferenceSample At(double t) const override;

 private:
  ScenarioParameters s_;
};

/// a_T = pulse_base + (pulse_peak - pulse_base) [S(t - pulse_t_on) - S(t - pulse_t_off)].
class PulseProfile final : public AccelerationProfile {
 public:
  explicit PulseProfile(const ScenarioParameters& s) : s_(s) {}
  emulator::ReferenceSample At(double t) const override;

 private:
  ScenarioParameters s_;
};

/// The bounds of a tabulated profile's cells: a_T within +-1e4 m/s^2 (1000 g), t up to 1e5 s.
inline constexpr double kMaxTabulatedAcceleration = 1e4;  // [m/s^2]
inline constexpr double kMaxTabulatedTime = 1e5;          // [s]

/// a_T from a table (t[s], a_T[m/s^2]), linear between rows and held after the last; v_T and x_T are
/// its exact integrals.
class TabulatedAccelerationProfile final : public AccelerationProfile {
 public:
  TabulatedAccelerationProfile(std::vector<double> t, std::vector<double> a_T, double v0, double x0);
  /// Reads a CSV with columns t[s] and a_T[m/s^2] (others ignored). Throws ConfigError naming the
  /// file, line, column and value.
  static TabulatedAccelerationProfile FromCsv(const std::string& path, double v0, double x0);
  /// The same from a stream; `path` names it in errors.
  static TabulatedAccelerationProfile FromCsv(std::istream& in, const std::string& path, double v0, double x0);
  emulator::ReferenceSample At(double t) const override;

 private:
  std::vector<double> t_, a_, v_, x_;  // knots and the integrals at each knot
};

/// "sine", "pulse", or the path of a CSV profile.
std::unique_ptr<AccelerationProfile> MakeAccelerationProfile(const std::string& name, const ScenarioParameters& s);

/// The composite disturbance Phi_D: a trapezoid of height dist_amp with raised-cosine edges of
/// dist_t_rise, starting at dist_t0 and holding dist_hold.
class TrapezoidDisturbance final : public emulator::ExternalForce {
 public:
  explicit TrapezoidDisturbance(const ScenarioParameters& s)
      : pulse_{s.dist_t0, s.dist_t0 + s.dist_t_rise + s.dist_hold, s.dist_amp, s.dist_t_rise,
               emulator::TrapezoidPulse::Edges::kRaisedCosine} {}
  double ForceAt(double t) const override;
  double onset() const { return pulse_.t0; }
  double fall_start() const { return pulse_.t1; }
  double end() const { return pulse_.t1 + pulse_.rise; }

 private:
  emulator::TrapezoidPulse pulse_;
};

/// Recorded valve inputs: rows (t, u_s, u_PC), each held until the next row's time.
class ValveInputSchedule {
 public:
  /// Reads a CSV with columns t[s], u_s[V], u_PC[V] (others ignored, so a trace.csv replays as is).
  /// The first row must be at t = 0, times strictly increasing, voltages within the plant's ranges.
  /// A path that is not a regular file, or over emulator::kMaxTableFileBytes, is refused.
  static ValveInputSchedule FromCsv(const std::string& path, const emulator::PlantParameters& plant);
  /// The same from a stream; `path` names it in errors.
  static ValveInputSchedule FromCsv(std::istream& in, const std::string& path, const emulator::PlantParameters& plant);
  emulator::ValveInputs At(double t) const;
  std::size_t size() const { return t_.size(); }

 private:
  std::vector<double> t_;
  std::vector<emulator::ValveInputs> inputs_;
};

}  // namespace hehpa::profiles
