// SPDX-License-Identifier: Apache-2.0
#include "hehpa/profiles/profiles.h"

#include <numbers>
#include <algorithm>
#include <cmath>
#include <fstream>

#include "csv_table.h"
#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/input_file.h"
#include "hehpa/emulator/number_format.h"

namespace hehpa::profiles {
using emulator::RaisedCosineStepIntegrals;

emulator::ReferenceSample SinusoidProfile::At(double t) const {
  const double w = 2 * std::numbers::pi * s_.sin_f;
  emulator::ReferenceSample r;
  r.a_T = s_.sin_A0 + s_.sin_A1 * std::sin(w * t);
  if (w > 0) {
    r.v_T = s_.v0 + s_.sin_A0 * t + s_.sin_A1 / w * (1 - std::cos(w * t));
    r.x_T = s_.x0 + s_.v0 * t + 0.5 * s_.sin_A0 * t * t + s_.sin_A1 / w * (t - std::sin(w * t) / w);
  } else {  // sin_f = 0: a constant a_T = sin_A0
    r.v_T = s_.v0 + s_.sin_A0 * t;
    r.x_T = s_.x0 + s_.v0 * t + 0.5 * s_.sin_A0 * t * t;
  }
  return r;
}

emulator::ReferenceSample PulseProfile::At(double t) const {
  const double height = s_.pulse_peak - s_.pulse_base;
  const emulator::RaisedCosineStepValue on = emulator::RaisedCosineStepIntegrals(t - s_.pulse_t_on, s_.pulse_t_rise);
  const emulator::RaisedCosineStepValue off = emulator::RaisedCosineStepIntegrals(t - s_.pulse_t_off, s_.pulse_t_rise);
  emulator::ReferenceSample r;
  r.a_T = s_.pulse_base + height * (on.s - off.s);
  r.v_T = s_.v0 + s_.pulse_base * t + height * (on.s1 - off.s1);
  r.x_T = s_.x0 + s_.v0 * t + 0.5 * s_.pulse_base * t * t + height * (on.s2 - off.s2);
  return r;
}

TabulatedAccelerationProfile::TabulatedAccelerationProfile(std::vector<double> t, std::vector<double> a_T, double v0,
                                                           double x0)
    : t_(std::move(t)), a_(std::move(a_T)) {
  v_.assign(t_.size(), v0);
  x_.assign(t_.size(), x0);
  for (std::size_t k = 1; k < t_.size(); ++k) {
    const double h = t_[k] - t_[k - 1];
    const double slope = (a_[k] - a_[k - 1]) / h;
    v_[k] = v_[k - 1] + a_[k - 1] * h + 0.5 * slope * h * h;
    x_[k] = x_[k - 1] + v_[k - 1] * h + 0.5 * a_[k - 1] * h * h + slope * h * h * h / 6;
  }
}

TabulatedAccelerationProfile TabulatedAccelerationProfile::FromCsv(const std::string& path, double v0, double x0) {
  std::ifstream in = emulator::OpenInputFile(path, "CSV file", emulator::kMaxTableFileBytes);
  return FromCsv(in, path, v0, x0);
}

TabulatedAccelerationProfile TabulatedAccelerationProfile::FromCsv(std::istream& in, const std::string& path, double v0,
                                                                   double x0) {
  CsvColumns csv = ReadCsvColumns(in, "CSV file '" + path + "'", {"t[s]", "a_T[m/s^2]"});
  const auto& t = csv.columns[0];
  const auto where = [&](std::size_t row) {
    return "CSV profile '" + path + "' line " + std::to_string(csv.line_numbers[row]);
  };
  if (t.front() != 0.0) {
    throw emulator::ConfigError(where(0) + ", column 't[s]': the first row must be at t = 0, got " +
                                emulator::FormatNumber(t.front()));
  }
  for (std::size_t k = 1; k < t.size(); ++k) {
    if (!(t[k] > t[k - 1])) {
      throw emulator::ConfigError(where(k) + ", column 't[s]': " + emulator::FormatNumber(t[k]) +
                                  " is not after the previous row's " + emulator::FormatNumber(t[k - 1]));
    }
  }
  // Finite rows can still overflow v_T and x_T into inf and the tracking errors into NaN, which the
  // figures skip: a run of a_T = 1e300 came out `ok` with no RMS at all.
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (std::abs(csv.columns[1][k]) > kMaxTabulatedAcceleration) {
      throw emulator::ConfigError(where(k) + ", column 'a_T[m/s^2]': " + emulator::FormatNumber(csv.columns[1][k]) +
                                  " is outside [-1e4, 1e4] m/s^2");
    }
    if (t[k] > kMaxTabulatedTime) {
      throw emulator::ConfigError(where(k) + ", column 't[s]': " + emulator::FormatNumber(t[k]) + " is after 1e5 s");
    }
  }
  return TabulatedAccelerationProfile(std::move(csv.columns[0]), std::move(csv.columns[1]), v0, x0);
}

emulator::ReferenceSample TabulatedAccelerationProfile::At(double t) const {
  // The knot at or before t (the first knot is at 0; before it, extrapolate from it).
  const auto upper = std::upper_bound(t_.begin(), t_.end(), t);
  const std::size_t k = upper == t_.begin() ? 0 : static_cast<std::size_t>(upper - t_.begin()) - 1;
  const double tau = t - t_[k];
  const double slope = k + 1 < t_.size() ? (a_[k + 1] - a_[k]) / (t_[k + 1] - t_[k]) : 0.0;
  emulator::ReferenceSample r;
  r.a_T = a_[k] + slope * tau;
  r.v_T = v_[k] + a_[k] * tau + 0.5 * slope * tau * tau;
  r.x_T = x_[k] + v_[k] * tau + 0.5 * a_[k] * tau * tau + slope * tau * tau * tau / 6;
  return r;
}

std::unique_ptr<AccelerationProfile> MakeAccelerationProfile(const std::string& name, const ScenarioParameters& s) {
  if (name == "sine") return std::make_unique<SinusoidProfile>(s);
  if (name == "pulse") return std::make_unique<PulseProfile>(s);
  if (name.size() > 4 && name.compare(name.size() - 4, 4, ".csv") == 0) {
    return std::make_unique<TabulatedAccelerationProfile>(TabulatedAccelerationProfile::FromCsv(name, s.v0, s.x0));
  }
  throw emulator::ConfigError("--profile '" + name + "': expected sine, pulse, or a .csv file");
}

double TrapezoidDisturbance::ForceAt(double t) const { return pulse_.At(t); }

ValveInputSchedule ValveInputSchedule::FromCsv(const std::string& path, const emulator::PlantParameters& plant) {
  std::ifstream in = emulator::OpenInputFile(path, "CSV file", emulator::kMaxTableFileBytes);
  return FromCsv(in, path, plant);
}

ValveInputSchedule ValveInputSchedule::FromCsv(std::istream& in, const std::string& path,
                                               const emulator::PlantParameters& plant) {
  const CsvColumns csv = ReadCsvColumns(in, "CSV file '" + path + "'", {"t[s]", "u_s[V]", "u_PC[V]"});
  ValveInputSchedule schedule;
  const auto& t = csv.columns[0];
  for (std::size_t k = 0; k < t.size(); ++k) {
    const std::string where = "valve input '" + path + "' line " + std::to_string(csv.line_numbers[k]);
    if (k == 0 && t[0] != 0.0) {
      throw emulator::ConfigError(where + ", column 't[s]': the first row must be at t = 0, got " +
                                  emulator::FormatNumber(t[0]));
    }
    if (k > 0 && !(t[k] > t[k - 1])) {
      throw emulator::ConfigError(where + ", column 't[s]': " + emulator::FormatNumber(t[k]) +
                                  " is not after the previous row's " + emulator::FormatNumber(t[k - 1]));
    }
    const emulator::ValveInputs u{csv.columns[1][k], csv.columns[2][k]};
    const auto check = [&](const char* column, double value, double lo, double hi) {
      if (value < lo || value > hi) {
        throw emulator::ConfigError(where + ", column '" + column + "': " + emulator::FormatNumber(value) +
                                    " V is outside [" + emulator::FormatNumber(lo) + ", " + emulator::FormatNumber(hi) +
                                    "] V");
      }
    };
    check("u_s[V]", u.u_s, plant.u_s_min, plant.u_s_max);
    check("u_PC[V]", u.u_PC, plant.u_PC_min, plant.u_PC_max);
    schedule.t_.push_back(t[k]);
    schedule.inputs_.push_back(u);
  }
  return schedule;
}

emulator::ValveInputs ValveInputSchedule::At(double t) const {
  const auto upper = std::upper_bound(t_.begin(), t_.end(), t);
  return upper == t_.begin() ? inputs_.front() : inputs_[static_cast<std::size_t>(upper - t_.begin()) - 1];
}

}  // namespace hehpa::profiles
