// SPDX-License-Identifier: Apache-2.0
// Parameter schema, files and overrides: every rejection names the key (or file) and the value.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/parameters.h"
#include "hehpa/hil/parameter_set.h"
#include "test_support.h"

namespace hehpa {
namespace {

using ::testing::HasSubstr;
using testing::TempDir;
using testing::WriteFile;

// Expects `action` to throw ConfigError whose message contains every one of `fragments`.
template <class F>
void ExpectConfigError(F&& action, std::initializer_list<const char*> fragments) {
  try {
    action();
    ADD_FAILURE() << "no ConfigError thrown";
  } catch (const ConfigError& e) {
    for (const char* fragment : fragments) EXPECT_THAT(e.what(), HasSubstr(fragment));
  }
}

TEST(ParametersTest, ReferenceSetHasThePapersValues) {
  const ParameterSet p = ReferenceParameters();
  EXPECT_EQ(p.plant.m_P, 75.0);
  EXPECT_EQ(p.plant.m_L, 951.0);
  EXPECT_EQ(p.plant.n_v, 0.012);   // printed "0, 012"
  EXPECT_EQ(p.plant.K_U, 3.4e-5);  // m/V, printed V/m
  EXPECT_EQ(p.plant.eta_H, 0.913);
  EXPECT_EQ(p.plant.p_ST, 1e7);
  EXPECT_EQ(p.plant.eta_mode, EtaMode::kConstant);
  EXPECT_EQ(p.plant.flow_force_mode, FlowForceMode::kCompliance);
  EXPECT_TRUE(p.plant.brake_sign);
  EXPECT_EQ(p.controller.alpha_P, 5);
  EXPECT_EQ(p.controller.gamma_P, 7);
  EXPECT_EQ(p.controller.T_s, 1e-4);
  EXPECT_EQ(p.scenario.t_end, 0.1);
  EXPECT_EQ(p.scenario.dist_t0, 0.05);
  EXPECT_NO_THROW(ValidateParameterSet(p));
}

TEST(ParametersTest, SchemaCoversEverySectionWithUnitsAndRanges) {
  std::map<std::string, int> per_section;
  for (const ParameterInfo& info : ParameterSchema()) {
    ++per_section[info.section];
    EXPECT_FALSE(info.unit.empty()) << info.key;
    EXPECT_FALSE(info.source.empty()) << info.key;
    const bool numeric = info.kind == ParameterInfo::Kind::kReal || info.kind == ParameterInfo::Kind::kInteger;
    EXPECT_EQ(numeric, !info.range.empty()) << info.key;
    EXPECT_EQ(info.kind == ParameterInfo::Kind::kChoice, !info.choices.empty()) << info.key;
  }
  EXPECT_EQ(per_section["plant"], 61);  // every key of hehpa-reference-params.json
  EXPECT_EQ(per_section["controller"], 47);
  EXPECT_EQ(per_section["scenario"], 17);
  EXPECT_GT(per_section["solver"], 0);
  EXPECT_EQ(per_section["sensors"], 1 + 6 * 9);  // seed, and six settings of each of nine channels
}

TEST(ParametersTest, JsonDumpRoundTripsThroughAParameterFile) {
  ParameterSet changed = ReferenceParameters();
  changed.plant.mu_d0 = 0.471;
  changed.controller.gamma_P = 8;
  changed.plant.eta_mode = EtaMode::kBlasius;
  TempDir dir;
  WriteFile(dir / "p.json", ParameterSetToJson(changed).dump());
  ParameterSet loaded = ReferenceParameters();
  ApplyParameterFile(loaded, dir / "p.json");
  EXPECT_EQ(ParameterSetToJson(loaded), ParameterSetToJson(changed));
}

TEST(ParametersTest, FileMayGiveValuesBareOrWithUnitAndKeepsOtherKeys) {
  TempDir dir;
  WriteFile(dir / "p.json", R"({"plant": {"m_L": 500, "b_P": {"value": 600.0, "unit": "N s/m"}},
                                "controller": {"raw_ref_B": false}})");
  ParameterSet p = ReferenceParameters();
  ApplyParameterFile(p, dir / "p.json");
  EXPECT_EQ(p.plant.m_L, 500.0);
  EXPECT_EQ(p.plant.b_P, 600.0);
  EXPECT_FALSE(p.controller.raw_ref_B);
  EXPECT_EQ(p.plant.m_P, 75.0);
}

TEST(ParametersTest, ShippedReferenceFileLoadsOverItself) {
  ParameterSet p = ReferenceParameters();
  EXPECT_NO_THROW(ApplyParameterFile(p, testing::SourcePath("params/hehpa_reference.json")));
  EXPECT_EQ(ParameterSetToJson(p), ParameterSetToJson(ReferenceParameters()));
}

TEST(ParametersTest, FileErrorsNameFileKeyAndValue) {
  TempDir dir;
  const auto apply = [&](const std::string& text) {
    WriteFile(dir / "p.json", text);
    ParameterSet p = ReferenceParameters();
    ApplyParameterFile(p, dir / "p.json");
  };
  ExpectConfigError([&] { apply(R"({"plant": {"m_X": 1}})"); }, {"p.json", "unknown key", "plant.m_X"});
  ExpectConfigError([&] { apply(R"({"plants": {"m_P": 1}})"); }, {"unknown section", "plants"});
  ExpectConfigError([&] { apply(R"({"controller": {"m_P": 1}})"); }, {"controller.m_P", "belongs to section 'plant'"});
  ExpectConfigError([&] { apply(R"({"plant": {"m_P": "heavy"}})"); }, {"plant.m_P", "expects a number", "heavy"});
  ExpectConfigError([&] { apply(R"({"controller": {"alpha_P": 5.5}})"); }, {"controller.alpha_P", "integer", "5.5"});
  ExpectConfigError([&] { apply(R"({"plant": {"brake_sign": 1}})"); }, {"plant.brake_sign", "true or false"});
  ExpectConfigError([&] { apply(R"({"plant": {"eta_mode": "linear"}})"); }, {"plant.eta_mode", "linear", "blasius"});
  ExpectConfigError([&] { apply(R"({"plant": {"m_P": -3}})"); }, {"plant.m_P", "-3", "out of range", "(0, 1e4]", "kg"});
  ExpectConfigError([&] { apply(R"({"plant": {"m_P": 1e999}})"); }, {"p.json"});  // not a finite JSON number
  ExpectConfigError([&] { apply(R"({"plant": {"m_P": {"value": 75, "unit": "lb"}}})"); },
                    {"plant.m_P", "unit", "lb", "kg"});
  ExpectConfigError([&] { apply(R"({"plant": {"m_P": {"value": 75, "range": "(0, 1e9]"}}})"); },
                    {"plant.m_P", "range", "(0, 1e4]"});
  ExpectConfigError([&] { apply(R"({"plant": {"m_P": {"unit": "kg"}}})"); }, {"plant.m_P", "no \"value\""});
  ExpectConfigError([&] { apply(R"({"plant": {"m_P": {"value": 1, "colour": "red"}}})"); }, {"colour"});
  ExpectConfigError([&] { apply("{\"plant\": {\"m_P\": 75,}}"); }, {"p.json", "not valid JSON"});
  ExpectConfigError([&] { apply("[1, 2]"); }, {"top level"});
  // A key given twice: nlohmann keeps the last silently, which dropped a whole section.
  ExpectConfigError([&] { apply(R"({"plant": {"m_P": 80}, "plant": {"m_L": 10}})"); },
                    {"p.json", "key 'plant' appears twice", "top-level"});
  ExpectConfigError([&] { apply(R"({"plant": {"m_P": 80, "m_P": 90}})"); }, {"key 'm_P' appears twice in 'plant'"});
  EXPECT_NO_THROW(apply(R"({"plant": {"m_P": {"value": 80}, "m_L": {"value": 10}}})"));  // same key, other objects
  ExpectConfigError(
      [&] {
        ParameterSet p = ReferenceParameters();
        ApplyParameterFile(p, dir / "missing.json");
      },
      {"missing.json", "cannot open"});
  ExpectConfigError(
      [&] {
        ParameterSet p = ReferenceParameters();
        ApplyParameterFile(p, dir.path().string());  // a directory is not a readable file
      },
      {dir.path().c_str()});
}

TEST(ParametersTest, OverridesParseByTypeAndRejectBadValues) {
  ParameterSet p = ReferenceParameters();
  ApplyParameterOverride(p, "m_L=500");
  ApplyParameterOverride(p, "plant.mu_d0=0.471");
  ApplyParameterOverride(p, "controller.gamma_P=8");
  ApplyParameterOverride(p, "brake_sign=off");
  ApplyParameterOverride(p, "eta_mode=blasius");
  EXPECT_EQ(p.plant.m_L, 500);
  EXPECT_EQ(p.plant.mu_d0, 0.471);
  EXPECT_EQ(p.controller.gamma_P, 8);
  EXPECT_FALSE(p.plant.brake_sign);
  EXPECT_EQ(p.plant.eta_mode, EtaMode::kBlasius);

  ExpectConfigError([&] { ApplyParameterOverride(p, "m_X=1"); }, {"--set m_X=1", "unknown key", "m_X"});
  ExpectConfigError([&] { ApplyParameterOverride(p, "scenario.m_P=1"); }, {"unknown key", "scenario.m_P"});
  ExpectConfigError([&] { ApplyParameterOverride(p, "m_P=nan"); }, {"plant.m_P", "nan", "not finite"});
  ExpectConfigError([&] { ApplyParameterOverride(p, "m_P=inf"); }, {"plant.m_P", "inf", "not finite"});
  ExpectConfigError([&] { ApplyParameterOverride(p, "m_P=12kg"); }, {"plant.m_P", "12kg"});
  ExpectConfigError([&] { ApplyParameterOverride(p, "m_P=0"); }, {"plant.m_P", "= 0", "out of range"});
  ExpectConfigError([&] { ApplyParameterOverride(p, "alpha_P=2.5"); }, {"controller.alpha_P", "2.5"});
  ExpectConfigError([&] { ApplyParameterOverride(p, "brake_sign=maybe"); }, {"plant.brake_sign", "maybe"});
  ExpectConfigError([&] { ApplyParameterOverride(p, "m_P"); }, {"key=value"});
  ExpectConfigError([&] { ApplyParameterOverride(p, "=3"); }, {"key=value"});
}

TEST(ParametersTest, CrossConstraintsNameBothKeys) {
  ParameterSet p = ReferenceParameters();
  p.plant.a_R = 0.05;
  ExpectConfigError([&] { ValidateParameterSet(p); }, {"plant.a_R", "0.05", "plant.a_P", "0.0189"});
  p = ReferenceParameters();
  p.controller.gamma_P = 11;  // not < 2 alpha
  ExpectConfigError([&] { ValidateParameterSet(p); }, {"alpha_P", "gamma_P", "11", "alpha < gamma < 2 alpha"});
  p = ReferenceParameters();
  p.plant.u_s_min = 5;
  p.plant.u_s_max = -5;
  ExpectConfigError([&] { ValidateParameterSet(p); }, {"u_s_min", "u_s_max"});
  p = ReferenceParameters();
  p.plant.H_S = 0.01;
  ExpectConfigError([&] { ValidateParameterSet(p); }, {"plant.H_S", "plant.D_S"});
}

}  // namespace
}  // namespace hehpa
