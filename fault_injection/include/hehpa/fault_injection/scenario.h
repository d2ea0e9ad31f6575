// SPDX-License-Identifier: Apache-2.0
#pragma once
// A fault scenario: timed faults on the plant, its sensors and its bus, and one seed for everything
// random in them. Loaded from YAML and validated like the parameters: an unknown key, a wrong type,
// a wrong unit or a value out of range is rejected with the fault, the key and the value named.
//
//   seed: 7
//   faults:
//     - kind: disturbance          # Phi_D of eq. 1
//       shape: half_sine           # trapezoid | pulse | half_sine | train | random | step
//       start: 30 ms               # a number is SI; a string carries its unit ("30 ms", "2 bar")
//       duration: 10 ms            # or end:; neither: until the end of the run
//       amplitude: 400 N
//     - kind: pad_wear             # mu_d0 of the plant only: the controller keeps its nominal
//       shape: ramp
//       start: 0
//       ramp: 50 ms
//       mu_d: 0.3
//
// Times are rounded to the I/O step: faults act at step boundaries.

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace hehpa::fault_injection {

inline constexpr double kForever = std::numeric_limits<double>::infinity();

/// At most this many faults per scenario: the trace's `faults` column is a bit mask held in a double.
inline constexpr std::size_t kMaxFaults = 52;

/// The fault keys that take whole numbers (a random disturbance's `count`, a bus fault's `burst`):
/// a campaign's range axis on one of them gives whole numbers.
inline constexpr std::array<std::string_view, 2> kIntegerFaultKeys{"count", "burst"};

/// How a value moves from its nominal to its faulted level.
enum class Shape { kStep, kRamp, kTrapezoid, kPulse, kHalfSine, kTrain, kRandom };

/// A force added to Phi_D [N].
struct DisturbanceFault {
  Shape shape = Shape::kTrapezoid;  ///< trapezoid, pulse, half_sine, train, random, step
  double amplitude_N = 0;           ///< peak force (random: the largest)
  double amplitude_min_N = 0;       ///< random: the smallest pulse
  double rise_s = 0;                ///< trapezoid/train/random edges (0: rectangular)
  double width_s = 0;               ///< train/random: each pulse's length
  double period_s = 0;              ///< train: pulse to pulse
  int count = 1;                    ///< random: pulses in the window
};

/// Any real plant parameter, stepped or ramped to `value` (or to nominal x `factor`).
struct ParameterFault {
  std::string key;             ///< a key of the plant section ("beta_E", "plant.V_B")
  Shape shape = Shape::kStep;  ///< step or ramp
  double value = 0;            ///< target, in the parameter's unit
  bool relative = false;       ///< `value` is a factor on the nominal
  double ramp_s = 0;           ///< ramp: time to reach the target
};

/// Oil viscosity drift: mu_visc follows the target or a temperature ramp through Andrade's law
/// mu(T) = mu_ref exp(B (1/T - 1/T_ref)); the pipe loss follows it (see FaultInjector).
struct ViscosityFault {
  Shape shape = Shape::kRamp;
  double ramp_s = 0;
  double mu_visc = 0;  ///< target [Pa s] (0: from the temperature)
  bool by_temperature = false;
  double temperature_from_C = 40, temperature_to_C = 40;
  double reference_temperature_C = 40;  ///< where mu_visc has its nominal value
  double andrade_B_K = 3466;            ///< ISO VG32 mineral oil: 32 cSt at 40 degC, 5.4 cSt at 100 degC
};

/// Brake-pad wear and fade: the plant's mu_d0 falls to `mu_d`; the chamber's volume may grow.
struct PadWearFault {
  Shape shape = Shape::kRamp;
  double ramp_s = 0;
  double mu_d = 0;           ///< the worn friction coefficient [-]
  double volume_factor = 1;  ///< V_B grows by this factor [-]
};

enum class SensorFaultMode { kBias, kDrift, kScale, kStuck, kNoise, kSpikes, kDropout };

/// What a sensor reports goes wrong (after the sensor model of the parameters).
struct SensorFault {
  int channel = 0;  ///< index into emulator::kSensorChannels
  SensorFaultMode mode = SensorFaultMode::kBias;
  double value = 0;        ///< bias: offset; stuck: the reading (NaN: the reading at the onset)
  double rate = 0;         ///< drift: offset per second
  double factor = 1;       ///< scale: reading x factor
  double sigma = 0;        ///< noise: standard deviation added
  double amplitude = 0;    ///< spikes: size (random sign)
  double probability = 0;  ///< spikes: per step
};

/// The messages a bus fault can hit (what the plant sends, what it receives).
enum class BusMessage { kSensors, kStatus, kCommand, kAll };
enum class BusFaultMode { kDrop, kDelay, kDuplicate, kReorder, kCorrupt, kErrorFrames, kBusOff };

/// A fault of the transport, on CAN and DDS alike (error frames and bus-off: CAN only).
struct BusFault {
  BusMessage message = BusMessage::kAll;
  BusFaultMode mode = BusFaultMode::kDrop;
  double probability = 1;  ///< drop/duplicate/reorder/corrupt: per message
  int burst = 1;           ///< drop: messages lost in a row once a drop starts
  double delay_s = 0;      ///< delay: fixed part
  double jitter_s = 0;     ///< delay: uniform extra in [0, jitter]
  double rate_hz = 0;      ///< error frames: how often
};

/// A number as a file gave it, in SI: the value and its SI unit ("-" for a plain number).
struct ReadQuantity {
  double si = 0;
  std::string unit;
};

struct Fault {
  std::string name;  ///< "faults[2]" unless named
  /// Each of its keys that holds a number, as read (what a campaign axis on faults[i].KEY set).
  std::map<std::string, ReadQuantity> numbers;
  double start_s = 0;
  double end_s = kForever;
  /// `trigger: bus`: the fault waits for a FaultCommand(start) on the bus and acts from the step
  /// after it, for its duration (start_s is 0, end_s the duration) or until a FaultCommand(stop).
  bool bus_trigger = false;
  std::variant<DisturbanceFault, ParameterFault, ViscosityFault, PadWearFault, SensorFault, BusFault> what;
  std::string Kind() const;
};

/// What a run must achieve to pass (a scenario's or a campaign spec's `acceptance`).
struct AcceptanceCriteria {
  double settle_after_s = 0.02;            ///< the error criteria look at t >= this
  std::optional<double> a_error_max;       ///< max |a_P - a_T| [m/s^2]
  std::optional<double> a_error_rms_max;   ///< RMS of a_P - a_T [m/s^2]
  std::optional<double> p_B_max;           ///< brake pressure limit [Pa]
  std::optional<double> p_S_min, p_S_max;  ///< supply pressure band [Pa]
  bool no_solver_failure = true;
};

struct FaultScenario {
  std::uint64_t seed = 1;
  std::vector<Fault> faults;
  std::optional<AcceptanceCriteria> acceptance;  ///< `acceptance:`, judged by sim and run (--junit)
  std::string origin;                            ///< file name, for messages
  bool HasBusFaults() const;
};

/// Parses and validates a scenario; `origin` names it in errors. Throws ConfigError.
FaultScenario ParseFaultScenario(const std::string& yaml_text, const std::string& origin);
/// Reads and parses a file. Throws ConfigError (unreadable file, invalid content).
FaultScenario LoadFaultScenario(const std::string& path);

/// Refuses criteria that would judge nothing in a run of `duration_s` (settle_after at or after its end).
void CheckAcceptanceFitsRun(const AcceptanceCriteria& criteria, double duration_s, const std::string& origin);
/// Refuses a scenario with a fault that could never act in the run it is given to: a time-triggered
/// fault starting at or after the run's end, a bus-triggered one when no controller is on a bus to
/// send its FaultCommand. Checks the scenario's acceptance criteria too. Throws ConfigError.
void CheckScenarioFitsRun(const FaultScenario& scenario, double duration_s, bool controller_on_bus);

/// A value with a unit, as scenario files write it: a bare number is SI; "30 ms", "2 bar",
/// "0.5 bar/s" carry theirs, which must measure `si_unit` ("s", "N", "Pa", "m", "Pa s", "Pa/s",
/// "-"). Returns the SI value or throws ConfigError naming `where`.
double ParseQuantity(const std::string& raw, const std::string& si_unit, const std::string& where);

std::string_view ToString(Shape shape);
std::string_view ToString(SensorFaultMode mode);
std::string_view ToString(BusMessage message);
std::string_view ToString(BusFaultMode mode);

}  // namespace hehpa::fault_injection
