// SPDX-License-Identifier: Apache-2.0
// Reference profiles (exact integrals), the disturbance, and the CSV loaders' validation.
#include <gtest/gtest.h>

#include <cmath>

#include "hehpa/emulator/errors.h"
#include "hehpa/profiles/profiles.h"
#include "hehpa/hil/parameter_set.h"
#include "test_support.h"

namespace hehpa {
namespace {

using testing::TempDir;
using testing::WriteFile;

// v_T and x_T are the integrals of a_T and v_T: check by central differences along the whole run.
void ExpectConsistentIntegrals(const AccelerationProfile& profile, double t_end) {
  const double h = 1e-6;
  for (double t = h; t < t_end; t += 7.3e-4) {
    const ReferenceSample before = profile.At(t - h), at = profile.At(t), after = profile.At(t + h);
    EXPECT_NEAR((after.v_T - before.v_T) / (2 * h), at.a_T, 1e-4) << t;
    EXPECT_NEAR((after.x_T - before.x_T) / (2 * h), at.v_T, 1e-7) << t;
  }
}

TEST(ProfilesTest, SinusoidStartsAtTheInitialConditionsAndIntegratesExactly) {
  const ScenarioParameters s = ReferenceParameters().scenario;
  const SinusoidProfile profile(s);
  EXPECT_EQ(profile.At(0).a_T, s.sin_A0);
  EXPECT_EQ(profile.At(0).v_T, s.v0);
  EXPECT_EQ(profile.At(0).x_T, s.x0);
  EXPECT_NEAR(profile.At(0.25 / s.sin_f).a_T, s.sin_A0 + s.sin_A1, 1e-12);  // peak at a quarter period
  ExpectConsistentIntegrals(profile, 0.1);
}

TEST(ProfilesTest, PulseHasItsBaseAndPeakAndIntegratesExactly) {
  const ScenarioParameters s = ReferenceParameters().scenario;
  const PulseProfile profile(s);
  EXPECT_EQ(profile.At(0.01).a_T, s.pulse_base);
  EXPECT_EQ(profile.At(0.05).a_T, s.pulse_peak);
  EXPECT_EQ(profile.At(0.09).a_T, s.pulse_base);
  EXPECT_NEAR(profile.At(s.pulse_t_on + 0.5 * s.pulse_t_rise).a_T, 0.5 * (s.pulse_base + s.pulse_peak), 1e-12);
  ExpectConsistentIntegrals(profile, 0.1);
}

TEST(ProfilesTest, DisturbanceIsATrapezoidInsideItsWindowOnly) {
  const ScenarioParameters s = ReferenceParameters().scenario;
  const TrapezoidDisturbance d(s);
  EXPECT_EQ(d.ForceAt(0.0), 0.0);
  EXPECT_EQ(d.ForceAt(s.dist_t0), 0.0);
  EXPECT_EQ(d.ForceAt(s.dist_t0 + s.dist_t_rise + 0.5 * s.dist_hold), s.dist_amp);
  EXPECT_NEAR(d.ForceAt(s.dist_t0 + 0.5 * s.dist_t_rise), 0.5 * s.dist_amp, 1e-9);
  EXPECT_EQ(d.ForceAt(d.end()), 0.0);
  EXPECT_EQ(d.ForceAt(0.09), 0.0);
  // Continuous: no jump larger than the raised cosine's slope allows over 1 us.
  for (double t = s.dist_t0 - 1e-4; t < d.end() + 1e-4; t += 1e-6) {
    EXPECT_LT(std::abs(d.ForceAt(t + 1e-6) - d.ForceAt(t)), s.dist_amp * 3.2e-6 / s.dist_t_rise);
  }
}

TEST(ProfilesTest, CsvProfileIsPiecewiseLinearWithExactIntegrals) {
  TempDir dir;
  WriteFile(dir / "ramp.csv", "# a ramp then a hold\nt[s],a_T[m/s^2]\n0,2\n0.01,4\n0.02,4\n");
  const auto profile = TabulatedAccelerationProfile::FromCsv(dir / "ramp.csv", 0.05, 0.001);
  EXPECT_DOUBLE_EQ(profile.At(0.005).a_T, 3.0);
  // v(0.01) = 0.05 + (2 + 4) / 2 * 0.01; x(0.01) = 0.001 + 0.05 * 0.01 + 2 * 0.01^2 / 2 + 200 * 0.01^3 / 6.
  EXPECT_NEAR(profile.At(0.01).v_T, 0.08, 1e-15);
  EXPECT_NEAR(profile.At(0.01).x_T, 0.001 + 0.0005 + 1e-4 + 200 * 1e-6 / 6, 1e-15);
  EXPECT_DOUBLE_EQ(profile.At(0.05).a_T, 4.0);  // held after the last row
  ExpectConsistentIntegrals(profile, 0.05);
}

TEST(ProfilesTest, CsvErrorsNameFileLineColumnAndValue) {
  TempDir dir;
  const auto load = [&](const std::string& text) {
    WriteFile(dir / "p.csv", text);
    return TabulatedAccelerationProfile::FromCsv(dir / "p.csv", 0, 0);
  };
  const auto expect = [&](const std::string& text, std::initializer_list<const char*> fragments) {
    try {
      load(text);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const ConfigError& e) {
      for (const char* f : fragments) EXPECT_NE(std::string(e.what()).find(f), std::string::npos) << e.what();
    }
  };
  expect("t,a\n0,1\n", {"p.csv", "no column 't[s]'"});
  expect("t[s],a_T[m/s^2]\n0,1\n0.1,abc\n", {"line 3", "a_T[m/s^2]", "abc", "not a number"});
  expect("t[s],a_T[m/s^2]\n0,1\n0.1,nan\n", {"line 3", "nan", "not finite"});
  expect("t[s],a_T[m/s^2]\n0,1\n0.1\n", {"line 3", "1 cells"});
  expect("t[s],a_T[m/s^2]\n0,1\n0.2,1\n0.1,1\n", {"line 4", "0.1", "not after", "0.2"});
  expect("t[s],a_T[m/s^2]\n0.01,1\n", {"line 2", "t = 0", "0.01"});
  expect("t[s],a_T[m/s^2]\n", {"no data rows"});
  EXPECT_THROW(TabulatedAccelerationProfile::FromCsv(dir / "missing.csv", 0, 0), ConfigError);
  EXPECT_THROW(MakeAccelerationProfile("triangle", ReferenceParameters().scenario), ConfigError);
}

TEST(ProfilesTest, ValveScheduleHoldsEachRowAndChecksVoltageRanges) {
  TempDir dir;
  const PlantParameters plant = ReferenceParameters().plant;
  WriteFile(dir / "u.csv", "t[s],u_s[V],u_PC[V],note[-]\n0,1,5,0\n0.002,-2,6,0\n");
  const ValveInputSchedule schedule = ValveInputSchedule::FromCsv(dir / "u.csv", plant);
  EXPECT_EQ(schedule.At(0).u_s, 1);
  EXPECT_EQ(schedule.At(0.0019).u_s, 1);
  EXPECT_EQ(schedule.At(0.002).u_s, -2);
  EXPECT_EQ(schedule.At(1.0).u_PC, 6);
  WriteFile(dir / "bad.csv", "t[s],u_s[V],u_PC[V]\n0,1,5\n0.001,12,5\n");
  try {
    ValveInputSchedule::FromCsv(dir / "bad.csv", plant);
    ADD_FAILURE();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("line 3, column 'u_s[V]': 12 V is outside [-10, 10]"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace hehpa
