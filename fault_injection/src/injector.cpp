// SPDX-License-Identifier: Apache-2.0
#include "hehpa/fault_injection/injector.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/number_format.h"
#include "hehpa/emulator/random.h"
#include "hehpa/emulator/sensors.h"
#include "hehpa/emulator/waveforms.h"

namespace hehpa::fault_injection {
namespace {

// The cross-key constraints (a_R < a_P, ...) that --set is held to, for a fault's target: a linear
// ramp between two values that keep them keeps them too.
void CheckConstraints(const emulator::PlantParameters& target, const std::string& where) {
  try {
    emulator::ValidatePlantParameters(target);
  } catch (const emulator::ConfigError& e) {
    throw emulator::ConfigError(where + ": at its target the " + e.what());
  }
}

// One pulse of force, acting over the steps [start, end).
struct Pulse {
  std::size_t fault = 0;
  StepWindow scheduled;  // relative to its fault's scheduled window (bus-triggered: shifted on trigger)
  StepWindow steps;
  emulator::TrapezoidPulse shape;  // t1 infinite for a step
};

std::string Describe(const Fault& f) {
  std::string text = f.name + " (" + f.Kind();
  std::visit(
      [&](const auto& what) {
        using T = std::decay_t<decltype(what)>;
        if constexpr (std::is_same_v<T, DisturbanceFault>) {
          text += " " + std::string(ToString(what.shape)) + " " + emulator::FormatNumber(what.amplitude_N) + " N";
        } else if constexpr (std::is_same_v<T, ParameterFault>) {
          text += " " + what.key + (what.relative ? " x" : " -> ") + emulator::FormatNumber(what.value);
        } else if constexpr (std::is_same_v<T, ViscosityFault>) {
          text += what.by_temperature ? " to " + emulator::FormatNumber(what.temperature_to_C) + " degC"
                                      : " mu_visc -> " + emulator::FormatNumber(what.mu_visc) + " Pa s";
        } else if constexpr (std::is_same_v<T, PadWearFault>) {
          text += " mu_d0 -> " + emulator::FormatNumber(what.mu_d);
        } else if constexpr (std::is_same_v<T, SensorFault>) {
          text += " " + std::string(emulator::kSensorChannels[static_cast<std::size_t>(what.channel)].name) + " " +
                  std::string(ToString(what.mode));
        } else {
          text += " " + std::string(ToString(what.message)) + " " + std::string(ToString(what.mode));
        }
      },
      f.what);
  return text + ")";
}

}  // namespace

StepWindow ToSteps(const Fault& fault, std::int64_t step_ns) {
  StepWindow w{emulator::StepAt(fault.start_s, step_ns), emulator::StepAt(fault.end_s, step_ns)};
  if (w.end <= w.start) w.end = w.start + 1;  // shorter than a step: it acts for one step
  return w;
}

// A parameter change: `apply` writes the level (0 nominal .. 1 fully faulted) into the parameters.
struct FaultInjector::Track {
  std::size_t fault = 0;
  StepWindow steps;
  std::int64_t ramp_steps = 0;  // 0: a step
  std::function<void(emulator::PlantParameters&, double level)> apply;
  double LevelAt(std::int64_t k) const {
    if (!steps.Contains(k)) return -1;  // inactive: nominal
    if (ramp_steps <= 0) return 1;
    return std::min(1.0, static_cast<double>(k - steps.start) / static_cast<double>(ramp_steps));
  }
};

struct FaultInjector::SensorState {
  std::size_t fault = 0;
  SensorFault spec;
  StepWindow steps;
  std::mt19937_64 rng;
  double stuck = std::numeric_limits<double>::quiet_NaN();
};

class FaultInjector::Force final : public emulator::ExternalForce {
 public:
  std::vector<Pulse> pulses;
  std::int64_t step = 0;  // set between steps, read inside the integration of that step
  double ForceAt(double t) const override {
    double total = 0;
    for (const Pulse& p : pulses) {
      if (p.steps.Contains(step)) total += p.shape.At(t);
    }
    return total;
  }
  bool JumpsAt(std::int64_t k) const {
    for (const Pulse& p : pulses) {
      if (p.shape.Discontinuous() && (p.steps.start == k || p.steps.end == k)) return true;
    }
    return false;
  }
};

FaultInjector::FaultInjector(const FaultScenario& scenario, const emulator::PlantParameters& nominal,
                             std::int64_t step_ns)
    : scenario_(scenario), nominal_(nominal), current_(nominal), step_ns_(step_ns), force_(std::make_shared<Force>()) {
  if (scenario_.faults.size() > kMaxFaults) {
    throw emulator::ConfigError(scenario_.origin + ": " + std::to_string(scenario_.faults.size()) +
                                " faults; at most " + std::to_string(kMaxFaults) + " per scenario");
  }
  const double step_s = emulator::StepSeconds(step_ns);
  const auto steps_of = [&](double seconds) { return emulator::StepAt(seconds, step_ns); };
  const auto time_of = [&](std::int64_t k) {
    return k == emulator::kNeverStep ? kForever : emulator::TimeOfStep(k, step_ns);
  };
  const emulator::PlantParameters p0 = nominal;
  for (std::size_t i = 0; i < scenario_.faults.size(); ++i) {
    const Fault& f = scenario_.faults[i];
    const StepWindow w = ToSteps(f, step_ns);
    windows_.push_back(w);
    const std::string where = scenario_.origin + ": " + f.name;
    if (const auto* d = std::get_if<DisturbanceFault>(&f.what)) {
      const auto add = [&](StepWindow pw, double amplitude, double rise, bool half_sine) {
        if (pw.end <= pw.start) pw.end = pw.start + 1;
        using Edges = emulator::TrapezoidPulse::Edges;
        force_->pulses.push_back(
            {i,
             pw,
             pw,
             {time_of(pw.start), time_of(pw.end), amplitude, rise, half_sine ? Edges::kHalfSine : Edges::kLinear}});
      };
      switch (d->shape) {
        case Shape::kStep: add({w.start, w.end}, d->amplitude_N, 0, false); break;
        case Shape::kPulse: add(w, d->amplitude_N, 0, false); break;
        case Shape::kTrapezoid: add(w, d->amplitude_N, d->rise_s, false); break;
        case Shape::kHalfSine: add(w, d->amplitude_N, 0, true); break;
        case Shape::kTrain: {
          for (double t = f.start_s; t < f.end_s - 0.5 * step_s; t += d->period_s) {
            add({steps_of(t), std::min(steps_of(t + d->width_s), w.end)}, d->amplitude_N, d->rise_s, false);
          }
          break;
        }
        case Shape::kRandom: {
          std::mt19937_64 rng(emulator::StreamSeed(scenario_.seed, i));
          for (int n = 0; n < d->count; ++n) {
            const double t = f.start_s + emulator::UniformDouble(rng) * (f.end_s - f.start_s - d->width_s);
            const double amplitude =
                d->amplitude_min_N + emulator::UniformDouble(rng) * (d->amplitude_N - d->amplitude_min_N);
            add({steps_of(t), std::min(steps_of(t + d->width_s), w.end)}, amplitude, d->rise_s, false);
          }
          break;
        }
        case Shape::kRamp: break;  // not a disturbance shape (rejected on load)
      }
    } else if (const auto* pf = std::get_if<ParameterFault>(&f.what)) {
      double& field = emulator::RealPlantParameter(current_, "plant." + pf->key, where);
      const double start_value = emulator::RealPlantParameter(nominal_, "plant." + pf->key, where);
      const double target = pf->relative ? start_value * pf->value : pf->value;
      // The target must be a value the parameter may take; a linear ramp then stays inside its range.
      emulator::PlantParameters probe = nominal_;
      emulator::SetRealPlantParameter(probe, "plant." + pf->key, target, where);
      CheckConstraints(probe, where);
      double* field_ptr = &field;
      tracks_.push_back(
          {i, w, steps_of(pf->ramp_s), [field_ptr, start_value, target](emulator::PlantParameters&, double level) {
             *field_ptr = start_value + (target - start_value) * level;
           }});
    } else if (const auto* v = std::get_if<ViscosityFault>(&f.what)) {
      const ViscosityFault spec = *v;
      const auto viscosity_at = [spec, p0](double level) {
        if (!spec.by_temperature) return p0.mu_visc + (spec.mu_visc - p0.mu_visc) * level;
        const double celsius = spec.temperature_from_C + (spec.temperature_to_C - spec.temperature_from_C) * level;
        return p0.mu_visc *
               std::exp(spec.andrade_B_K * (1.0 / (celsius + 273.15) - 1.0 / (spec.reference_temperature_C + 273.15)));
      };
      for (double level : {0.0, 1.0}) {
        emulator::PlantParameters probe = nominal_;
        emulator::SetRealPlantParameter(probe, "plant.mu_visc", viscosity_at(level), where + ": viscosity");
        CheckConstraints(probe, where);
      }
      tracks_.push_back({i, w, steps_of(spec.ramp_s), [viscosity_at, p0](emulator::PlantParameters& p, double level) {
                           p.mu_visc = viscosity_at(level);
                           // Blasius: the loss is proportional to mu^(1/4) at the same flow.
                           const double loss = (1.0 - p0.eta_H) * std::pow(p.mu_visc / p0.mu_visc, 0.25);
                           p.eta_H = std::clamp(1.0 - loss, 0.05, 1.0);
                         }});
    } else if (const auto* pw = std::get_if<PadWearFault>(&f.what)) {
      const PadWearFault spec = *pw;
      emulator::PlantParameters probe = nominal_;
      emulator::SetRealPlantParameter(probe, "plant.mu_d0", spec.mu_d, where + ": mu_d");
      emulator::SetRealPlantParameter(probe, "plant.V_B", p0.V_B * spec.volume_factor, where + ": volume_factor");
      CheckConstraints(probe, where);
      tracks_.push_back({i, w, steps_of(spec.ramp_s), [spec, p0](emulator::PlantParameters& p, double level) {
                           p.mu_d0 = p0.mu_d0 + (spec.mu_d - p0.mu_d0) * level;
                           p.V_B = p0.V_B * (1.0 + (spec.volume_factor - 1.0) * level);
                         }});
    } else if (const auto* s = std::get_if<SensorFault>(&f.what)) {
      SensorState state;
      state.fault = i;
      state.spec = *s;
      state.steps = w;
      state.rng.seed(emulator::StreamSeed(scenario_.seed, i));
      sensors_.push_back(state);
    }
  }
  track_levels_.assign(tracks_.size(), -1);
  nominal_windows_ = windows_;
  // A bus-triggered fault is scheduled as if it started at step 0, and waits, inactive, for its
  // trigger.
  for (std::size_t i = 0; i < scenario_.faults.size(); ++i) {
    if (scenario_.faults[i].bus_trigger) SetWindow(i, StepWindow{emulator::kNeverStep, emulator::kNeverStep});
  }
}

void FaultInjector::SetWindow(std::size_t fault, StepWindow w) {
  windows_[fault] = w;
  const std::int64_t shift = w.start == emulator::kNeverStep ? 0 : w.start - nominal_windows_[fault].start;
  const auto moved = [&](StepWindow scheduled) {
    if (w.start == emulator::kNeverStep) return StepWindow{emulator::kNeverStep, emulator::kNeverStep};
    StepWindow m{scheduled.start + shift,
                 scheduled.end == emulator::kNeverStep ? emulator::kNeverStep : scheduled.end + shift};
    m.end = std::min(m.end, w.end);
    return m;
  };
  for (Track& t : tracks_) {
    if (t.fault == fault) t.steps = moved(nominal_windows_[fault]);
  }
  for (SensorState& s : sensors_) {
    if (s.fault == fault) s.steps = moved(nominal_windows_[fault]);
  }
  for (Pulse& p : force_->pulses) {
    if (p.fault != fault) continue;
    p.steps = moved(p.scheduled);
    if (p.steps.start != emulator::kNeverStep) {
      p.shape.t0 = emulator::TimeOfStep(p.steps.start, step_ns_);
      // A pulse cut short by a stop keeps its shape's length (it is truncated, not squeezed).
      const std::int64_t scheduled_end =
          p.scheduled.end == emulator::kNeverStep ? emulator::kNeverStep : p.scheduled.end + shift;
      p.shape.t1 = scheduled_end == emulator::kNeverStep ? kForever : emulator::TimeOfStep(scheduled_end, step_ns_);
    }
  }
}

bool FaultInjector::Trigger(int fault, bool start, std::int64_t k) {
  const double t = emulator::TimeOfStep(k, step_ns_);
  if (fault < 0 || static_cast<std::size_t>(fault) >= scenario_.faults.size() ||
      !scenario_.faults[static_cast<std::size_t>(fault)].bus_trigger) {
    events_.push_back(
        {k, t, "fault command ignored: the scenario has no bus-triggered fault " + std::to_string(fault)});
    return false;
  }
  const auto i = static_cast<std::size_t>(fault);
  const StepWindow nominal = nominal_windows_[i];
  if (start) {
    SetWindow(i, {k, nominal.end == emulator::kNeverStep ? emulator::kNeverStep : k + (nominal.end - nominal.start)});
  } else if (windows_[i].start != emulator::kNeverStep) {
    SetWindow(i, {windows_[i].start, std::min(windows_[i].end, std::max(k, windows_[i].start))});
  }
  events_.push_back({k, t, std::string("fault command: ") + (start ? "start " : "stop ") + scenario_.faults[i].name});
  return true;
}

FaultInjector::~FaultInjector() = default;

void FaultInjector::Attach(emulator::PlantRuntime& runtime) {
  if (!force_->pulses.empty()) runtime.AddForce(force_);
}

void FaultInjector::BeginStep(std::int64_t k, emulator::PlantRuntime& runtime) {
  // Window starts and ends, for the log and the trace's faults column.
  std::uint64_t mask = 0;
  for (std::size_t i = 0; i < windows_.size(); ++i) {
    if (windows_[i].Contains(k)) mask |= std::uint64_t{1} << i;
  }
  const double t = emulator::TimeOfStep(k, step_ns_);
  for (std::size_t i = 0; i < windows_.size(); ++i) {
    const std::uint64_t bit = std::uint64_t{1} << i;
    if ((mask & bit) != (active_mask_ & bit) || (k == 0 && (mask & bit))) {
      events_.push_back(
          {k, t, std::string(mask & bit ? "fault start: " : "fault end: ") + Describe(scenario_.faults[i])});
    }
  }
  active_mask_ = mask;

  // Parameters: recomputed from the nominal set whenever a track's level moves.
  bool changed = false;
  for (std::size_t i = 0; i < tracks_.size(); ++i) {
    const double level = tracks_[i].LevelAt(k);
    if (level != track_levels_[i]) changed = true;
    track_levels_[i] = level;
  }
  if (changed) {
    current_ = nominal_;
    for (std::size_t i = 0; i < tracks_.size(); ++i) {
      if (track_levels_[i] >= 0) tracks_[i].apply(current_, track_levels_[i]);
    }
    runtime.SetPlantParameters(current_);  // reinitializes the solver at t_k
  } else if (force_->JumpsAt(k)) {
    runtime.Reinitialize();
  }
  force_->step = k;
}

emulator::ChannelMask FaultInjector::ApplySensorFaults(std::int64_t k, emulator::PlantMeasurement& reading) {
  if (!has_delivered_) {
    delivered_ = reading;
    has_delivered_ = true;
  }
  emulator::ChannelMask dropped = 0;
  const double t = emulator::TimeOfStep(k, step_ns_);
  for (SensorState& s : sensors_) {
    if (!s.steps.Contains(k)) continue;
    double& value = reading.*emulator::kSensorChannels[static_cast<std::size_t>(s.spec.channel)].field;
    const double onset_t = emulator::TimeOfStep(s.steps.start, step_ns_);  // the window is active: start is a step
    switch (s.spec.mode) {
      case SensorFaultMode::kBias: value += s.spec.value; break;
      case SensorFaultMode::kDrift: value += s.spec.rate * (t - onset_t); break;
      case SensorFaultMode::kScale: value *= s.spec.factor; break;
      case SensorFaultMode::kStuck:
        if (k == s.steps.start) s.stuck = std::isnan(s.spec.value) ? value : s.spec.value;
        value = s.stuck;
        break;
      case SensorFaultMode::kNoise: value += s.spec.sigma * emulator::StandardGaussian(s.rng); break;
      case SensorFaultMode::kSpikes: {
        const double u = emulator::UniformDouble(s.rng), sign = emulator::UniformDouble(s.rng) < 0.5 ? -1.0 : 1.0;
        if (u < s.spec.probability) value += sign * s.spec.amplitude;
        break;
      }
      case SensorFaultMode::kDropout: dropped |= emulator::ChannelBit(static_cast<std::size_t>(s.spec.channel)); break;
    }
  }
  // A dropped channel delivers nothing: the reading keeps the last one that was delivered.
  for (std::size_t i = 0; i < emulator::kSensorChannelCount; ++i) {
    double emulator::PlantMeasurement::*field = emulator::kSensorChannels[i].field;
    if (dropped & emulator::ChannelBit(i)) {
      reading.*field = delivered_.*field;
    } else {
      delivered_.*field = reading.*field;
    }
  }
  return dropped;
}

std::vector<FaultEvent> FaultInjector::TakeEvents() {
  std::vector<FaultEvent> out;
  out.swap(events_);
  return out;
}

}  // namespace hehpa::fault_injection
