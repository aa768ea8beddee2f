// Sparkplug B payloads and topics below the process level (issue 27;
// integration_standard_outputs runs them against mosquitto with a host of
// its own): births declare every metric with its datatype and unit, data
// carries values, NDEATH has no seq, rebirth commands and STATE are read.
#include <gtest/gtest.h>

#include <map>
#include <string>
#include <variant>

#include "boomsense/live/sparkplug_payload.hpp"

namespace sp = boomsense::live::sparkplug;
namespace bl = boomsense::live;

namespace {
std::map<std::string, sp::Metric> by_name(const sp::Decoded& d) {
  std::map<std::string, sp::Metric> m;
  for (const auto& x : d.metrics) m[x.name] = x;
  return m;
}
}  // namespace

TEST(Sparkplug, GivenTheTopicRulesThenNodeDeviceAndStateTopicsAreTheSpecifications) {
  EXPECT_EQ(sp::topic("forestry", "NBIRTH", "k1"), "spBv1.0/forestry/NBIRTH/k1");
  EXPECT_EQ(sp::topic("forestry", "DDATA", "k1", "boom"), "spBv1.0/forestry/DDATA/k1/boom");
  EXPECT_EQ(sp::state_topic("scada"), "spBv1.0/STATE/scada");
  EXPECT_FALSE(sp::id_problem("a/b").empty());
  EXPECT_FALSE(sp::id_problem("a+b").empty());
  EXPECT_TRUE(sp::id_problem("kesla-305t.01").empty());
}

TEST(Sparkplug, GivenABirthThenEveryMetricHasItsDatatypeAndUnitAndNullImpactsBeforeTheFirst) {
  bl::Snapshot s;
  s.now_s = 1'700'000'000.5;
  s.estimate.valid = true;
  s.estimate.t_s = 1'700'000'000.25;
  s.estimate.q.q2_rad = 23.5 * 3.14159265358979323846 / 180.0;  // the contract is SI; the channel says deg
  std::vector<sp::Metric> boom = sp::boom_pose_metrics(s);
  for (auto& m : sp::boom_impact_metrics(nullptr)) boom.push_back(m);
  const auto d = sp::decode(sp::encode(1'700'000'000'500, 1, boom, true));
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->seq, 1u);
  EXPECT_EQ(d->timestamp_ms, 1'700'000'000'500u);
  const auto m = by_name(*d);
  ASSERT_TRUE(m.count("Pose/q2 lift"));
  EXPECT_EQ(m.at("Pose/q2 lift").type, sp::DataType::kDouble);
  EXPECT_EQ(m.at("Pose/q2 lift").unit, "deg");
  EXPECT_NEAR(std::get<double>(m.at("Pose/q2 lift").value), 23.5, 1e-12);
  EXPECT_EQ(m.at("Pose/q2 lift").timestamp_ms, 1'700'000'000'250u);  // the estimate's time
  EXPECT_EQ(m.at("Pose/q4 extension").unit, "m");
  EXPECT_EQ(m.at("Pose/still").type, sp::DataType::kBoolean);
  EXPECT_EQ(m.at("Quality/q2").type, sp::DataType::kString);
  EXPECT_EQ(m.at("Impact/id").type, sp::DataType::kUInt64);
  EXPECT_TRUE(std::holds_alternative<std::monostate>(m.at("Impact/id").value));  // is_null
  // Data messages carry no units.
  const auto data = sp::decode(sp::encode(1, 2, boom, false));
  EXPECT_TRUE(by_name(*data).at("Pose/q2 lift").unit.empty());
}

TEST(Sparkplug, GivenAnImpactThenItsMetricsCarryItsTimeAndValues) {
  bl::ImpactEstimate r;
  r.id = 7;
  r.t_s = 1'700'000'001.125;
  r.span = 2;
  r.primary_unit = 3;
  r.magnitude_mps2 = 55.5;
  const auto m = by_name(*sp::decode(sp::encode(5, 9, sp::boom_impact_metrics(&r), false)));
  EXPECT_EQ(std::get<uint64_t>(m.at("Impact/id").value), 7u);
  EXPECT_EQ(m.at("Impact/id").timestamp_ms, 1'700'000'001'125u);
  EXPECT_EQ(std::get<uint64_t>(m.at("Impact/span").value), 2u);  // Int32 in int_value
  EXPECT_EQ(std::get<double>(m.at("Impact/magnitude").value), 55.5);
}

TEST(Sparkplug, GivenNodeBirthAndDeathThenBdSeqIsInt64AndDeathHasNoSeq) {
  const auto birth = sp::decode(sp::encode(1, 0, sp::node_birth_metrics(5, "k1"), true));
  const auto bm = by_name(*birth);
  EXPECT_EQ(birth->seq, 0u);
  EXPECT_EQ(bm.at("bdSeq").type, sp::DataType::kInt64);
  EXPECT_EQ(std::get<uint64_t>(bm.at("bdSeq").value), 5u);
  EXPECT_FALSE(std::get<bool>(bm.at("Node Control/Rebirth").value));
  const auto death = sp::decode(sp::encode(1, std::nullopt, sp::ndeath_metrics(5), false));
  EXPECT_FALSE(death->seq.has_value());
  EXPECT_EQ(std::get<uint64_t>(by_name(*death).at("bdSeq").value), 5u);
}

TEST(Sparkplug, GivenCommandsAndStatesThenRebirthAndOnlineAreReadAndJunkRefused) {
  EXPECT_TRUE(sp::asks_rebirth(*sp::decode(
      sp::encode(1, std::nullopt, {sp::Metric{"Node Control/Rebirth", sp::DataType::kBoolean, true, "", 0}}, false))));
  EXPECT_FALSE(sp::asks_rebirth(*sp::decode(
      sp::encode(1, std::nullopt, {sp::Metric{"Node Control/Rebirth", sp::DataType::kBoolean, false, "", 0}}, false))));
  EXPECT_FALSE(sp::decode(std::string("\xff\xff\xff", 3)).has_value());
  const auto on = sp::parse_state(R"({"online":true,"timestamp":1700000000000})");
  ASSERT_TRUE(on.has_value());
  EXPECT_TRUE(on->online);
  EXPECT_EQ(on->timestamp_ms, 1'700'000'000'000u);
  EXPECT_FALSE(sp::parse_state("ONLINE").has_value());  // Sparkplug 2's plain text
  EXPECT_FALSE(sp::parse_state(R"({"online":"yes"})").has_value());
}
