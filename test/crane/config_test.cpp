#include <filesystem>
#include <numbers>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "boomsense/crane/config.hpp"
#include "boomsense/protocol/files.hpp"
#include "error_message.hpp"

namespace bc = boomsense::crane;

namespace {
std::string error_of(const std::string& text) {
  return boomsense::testing::error_message([&] { bc::parse_crane_config(text, "crane.toml"); });
}
}  // namespace

TEST(CraneConfig, GivenCommittedDefaultFileWhenLoadedThenSixUnitsAndTableGeometry) {
  const auto config = bc::load_crane_config(std::filesystem::path(BOOMSENSE_SOURCE_DIR) / "config/crane.toml");
  ASSERT_EQ(config.serial_by_unit.size(), 6u);
  EXPECT_EQ(config.serial_by_unit.at(1), 1193046u);
  EXPECT_EQ(config.unit_of_serial(1193051u), 6);
  EXPECT_FALSE(config.unit_of_serial(42u).has_value());
  EXPECT_DOUBLE_EQ(config.geometry.tip_links[2].a_m, 2.99);
}

TEST(CraneConfig, GivenGeometryOverridesWhenParsedThenOnlyThoseFieldsChange) {
  const auto config = bc::parse_crane_config(R"(
version = 1
[units]
2 = 77
[geometry]
unit1_below_pivot_m = 0.75
unit6_position_m = [-2, 0, 0.5]
[geometry.tip.link3]
a_m = 3.10
[geometry.unit3.link4]
d_m = 0.5
theta_deg = -80
)",
                                             "crane.toml");
  EXPECT_EQ(config.serial_by_unit.at(2), 77u);
  EXPECT_DOUBLE_EQ(config.geometry.unit1_below_pivot_m, 0.75);
  EXPECT_DOUBLE_EQ(config.geometry.unit6_position_m.x(), -2.0);
  EXPECT_DOUBLE_EQ(config.geometry.tip_links[2].a_m, 3.10);
  EXPECT_EQ(config.geometry.tip_links[2].variable, bc::LinkVariable::kQ3);  // variable kept
  const auto& link4 = config.geometry.unit_chains[1].links[0];
  EXPECT_DOUBLE_EQ(link4.d_m, 0.5);
  EXPECT_NEAR(link4.theta_rad, -80 * std::numbers::pi / 180, 1e-15);
  EXPECT_DOUBLE_EQ(link4.a_m, -0.24);
}

TEST(CraneConfig, GivenBadInputWhenParsedThenOneLineErrorNamesWhatAndWhere) {
  EXPECT_EQ(error_of("[units]\n7 = 1\n"), "crane.toml:2: units: '7' is not a unit number 1..6");
  EXPECT_EQ(error_of("[units]\n1 = 16777216\n"), "crane.toml:2: units.1: serial must be an integer in 0..16777215");
  EXPECT_EQ(error_of("[units]\n1 = 5\n2 = 5\n"), "crane.toml:3: units.2: serial 5 used twice");
  EXPECT_NE(error_of("[geometry.unit3.link2]\na_m = 1\n").find("not in link4..5"), std::string::npos);
  EXPECT_NE(error_of("[geometry.tip.link1]\nalpha = 1\n").find("unknown key 'geometry.tip.link1.alpha'"),
            std::string::npos);
  EXPECT_NE(error_of("colour = 1\n").find("unknown key 'colour'"), std::string::npos);
  EXPECT_EQ(error_of("version = 2\n"), "crane.toml:1: version must be 1");
  EXPECT_NE(error_of("[units\n").find("crane.toml:1"), std::string::npos);
  EXPECT_THROW(bc::load_crane_config("/nonexistent/crane.toml"), std::runtime_error);
}

TEST(CraneConfig, GivenACanReferenceTableThenTheCraneParserLeavesItToTheCanLibrary) {
  const auto config = bc::parse_crane_config("[units]\n1 = 5\n[can.reference]\nsource_address = 0x81\n", "crane.toml");
  EXPECT_EQ(config.serial_by_unit.at(1), 5u);
  EXPECT_NE(error_of("can = 3\n").find("can must be a table"), std::string::npos);
}

TEST(CraneConfig, GivenAnIndexTooLargeForAnIntThenATypedErrorNamesFileAndLineNotAStoiException) {
  try {
    bc::parse_crane_config("[geometry.tip.link99999999999]\na_m = 1\n", "crane.toml");
    FAIL();
  } catch (const boomsense::protocol::ParseError& e) {
    EXPECT_EQ(e.file(), "crane.toml");
    EXPECT_EQ(e.line(), 1u);
    EXPECT_NE(e.reason().find("link99999999999"), std::string::npos) << e.what();
  }
}

TEST(CraneConfig, GivenATelemetryTableThenTheCraneIdIsReadAndABadOneNamesTheLine) {
  EXPECT_EQ(bc::parse_crane_config("[telemetry]\ncrane_id = \"kesla-305t.01\"\n", "crane.toml").crane_id,
            "kesla-305t.01");
  EXPECT_TRUE(bc::parse_crane_config("version = 1\n", "crane.toml").crane_id.empty());
  EXPECT_EQ(error_of("[telemetry]\ncrane_id = \"a/b\"\n"),
            "crane.toml:2: telemetry.crane_id holds '/' (an MQTT topic level: A-Z a-z 0-9 . _ - only)");
  EXPECT_EQ(error_of("[telemetry]\ncrane_id = \"\"\n"), "crane.toml:2: telemetry.crane_id is empty");
  EXPECT_EQ(error_of("[telemetry]\ncrane_id = 5\n"), "crane.toml:2: telemetry.crane_id must be a string");
  EXPECT_EQ(error_of("[telemetry]\nbroker = \"x\"\n"),
            "crane.toml:2: unknown key 'telemetry.broker' (crane_id, sparkplug_group, sparkplug_host)");
}

TEST(CraneConfig, GivenSparkplugKeysThenGroupAndHostAreReadAndEachMustBeATopicLevel) {
  const bc::CraneConfig c = bc::parse_crane_config(
      "[telemetry]\ncrane_id = \"k1\"\nsparkplug_group = \"forestry\"\nsparkplug_host = \"scada-1\"\n", "crane.toml");
  EXPECT_EQ(c.sparkplug_group, "forestry");
  EXPECT_EQ(c.sparkplug_host, "scada-1");
  EXPECT_EQ(error_of("[telemetry]\nsparkplug_group = \"a+b\"\n"),
            "crane.toml:2: telemetry.sparkplug_group holds '+' (an MQTT topic level: A-Z a-z 0-9 . _ - only)");
  EXPECT_EQ(error_of("[telemetry]\n\nsparkplug_host = 1\n"), "crane.toml:3: telemetry.sparkplug_host must be a string");
}
