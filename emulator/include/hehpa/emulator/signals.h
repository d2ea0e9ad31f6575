// SPDX-License-Identifier: Apache-2.0
#pragma once
// Plain data that crosses the boundary between the plant and whatever drives it (the in-process
// reference controller, a transport, a controller box on the bus). SI units.

namespace hehpa::emulator {

/// Valve voltages, held over an I/O step (zero-order hold).
struct ValveInputs {
  double u_s = 0;   ///< servo valve voltage [V]
  double u_PC = 0;  ///< pressure-control valve voltage [V]
};

/// Spool position setpoints for valves with on-board electronics, which close their own spool position
/// loops (the CiA 408 split): what a controller sends instead of voltages with --valve-electronics on.
struct SpoolSetpoints {
  double chi_SVT = 0;  ///< servo valve spool position setpoint [m]
  double chi_PCT = 0;  ///< pressure-control valve spool position setpoint [m]
};

/// What the rig's sensors report: accelerometer, velocity and position sensors, brake and supply
/// pressure transducers, and the two valves' spool position/velocity feedback.
struct PlantMeasurement {
  double a_P = 0;    ///< piston acceleration [m/s^2]
  double v_P = 0;    ///< piston velocity [m/s]
  double x_P = 0;    ///< piston position [m]
  double p_B = 0;    ///< brake chamber pressure [Pa]
  double p_S = 0;    ///< supply pressure [Pa]
  double x_SV = 0;   ///< servo spool position [m]
  double dx_SV = 0;  ///< servo spool velocity [m/s]
  double x_PC = 0;   ///< pressure-control spool position [m]
  double dx_PC = 0;  ///< pressure-control spool velocity [m/s]
};

/// One sample of the reference trajectory of the piston.
struct ReferenceSample {
  double a_T = 0;  ///< target acceleration [m/s^2]
  double v_T = 0;  ///< target velocity [m/s]
  double x_T = 0;  ///< target position [m]
};

}  // namespace hehpa::emulator
