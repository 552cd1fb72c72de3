// Parsing of order and instantActions: valid messages become values, every
// malformed one is one error of the spec's type naming the field.

#include "core/config/config_json.hpp"
#include "core/fleet/vda_messages.hpp"
#include "tests/core/fleet/fleet_test_support.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

using namespace mecanumd::fleet;
using namespace mecanumd::fleet::test;
using nlohmann::json;
using ::testing::HasSubstr;

namespace {

std::string Ref(const VdaError& e, const std::string& key) {
  for (const auto& [k, v] : e.references) {
    if (k == key) return v;
  }
  return "<none>";
}

Rejection MustReject(const json& j) {
  auto r = ParseOrder(j.dump(), kSelf);
  EXPECT_TRUE(std::holds_alternative<Rejection>(r)) << j.dump();
  return std::holds_alternative<Rejection>(r) ? std::get<Rejection>(r) : Rejection{};
}

const json kThree = OrderJson("o1", 0, {{"A", 0, 0}, {"B", 1, 0}, {"C", 1, 1}});

}  // namespace

TEST(VdaOrderParse, ValidThreeNodeOrder) {
  const Order o = MustParse(kThree);
  EXPECT_EQ(o.order_id, "o1");
  ASSERT_EQ(o.nodes.size(), 3u);
  ASSERT_EQ(o.edges.size(), 2u);
  EXPECT_EQ(o.nodes[2].sequence_id, 4u);
  EXPECT_EQ(o.edges[1].sequence_id, 3u);
  EXPECT_DOUBLE_EQ(o.nodes[1].position->x, 1.0);
  EXPECT_DOUBLE_EQ(o.nodes[1].position->allowed_deviation_xy, 0.1);
}

TEST(VdaOrderParse, SchemaViolationsAreValidationErrorsNamingTheField) {
  struct Case {
    std::string name;
    std::function<void(json&)> change;
    std::string field;
  };
  const std::vector<Case> cases = {
      {"missing orderId", [](json& j) { j.erase("orderId"); }, "/orderId"},
      {"orderUpdateId string", [](json& j) { j["orderUpdateId"] = "1"; }, "/orderUpdateId"},
      {"negative update id", [](json& j) { j["orderUpdateId"] = -1; }, "/orderUpdateId"},
      {"released not bool", [](json& j) { j["nodes"][1]["released"] = 1; }, "/nodes/1/released"},
      {"x string", [](json& j) { j["nodes"][2]["nodePosition"]["x"] = "1"; }, "/nodes/2/nodePosition/x"},
      {"theta out of range", [](json& j) { j["nodes"][2]["nodePosition"]["theta"] = 4.0; }, "/nodes/2/nodePosition/theta"},
      {"unknown top field", [](json& j) { j["speed"] = 3; }, "/speed"},
      {"unknown node field", [](json& j) { j["nodes"][0]["colour"] = "red"; }, "/nodes/0/colour"},
      {"bad blocking type", [](json& j) { j["nodes"][0]["actions"] = json::array({{{"actionType", "x"}, {"actionId", "a"}, {"blockingType", "MAYBE"}}}); },
       "/nodes/0/actions/0/blockingType"},
      {"missing actions", [](json& j) { j["edges"][0].erase("actions"); }, "/edges/0/actions"},
      {"wrong serial", [](json& j) { j["serialNumber"] = "robot-2"; }, "/serialNumber"},
      {"wrong manufacturer", [](json& j) { j["manufacturer"] = "acme"; }, "/manufacturer"},
      {"version 1", [](json& j) { j["version"] = "1.1.0"; }, "/version"},
      {"bad timestamp", [](json& j) { j["timestamp"] = "yesterday"; }, "/timestamp"},
      {"empty nodeId", [](json& j) { j["nodes"][1]["nodeId"] = ""; }, "/nodes/1/nodeId"},
      {"huge id", [](json& j) { j["orderId"] = std::string(5000, 'x'); }, "/orderId"},
  };
  for (const Case& c : cases) {
    json j = kThree;
    c.change(j);
    const Rejection r = MustReject(j);
    ASSERT_EQ(r.size(), 1u) << c.name;
    EXPECT_EQ(r[0].type, "validationError") << c.name;
    EXPECT_EQ(r[0].level, "WARNING") << c.name;
    EXPECT_EQ(Ref(r[0], "field"), c.field) << c.name << ": " << r[0].description;
    EXPECT_EQ(Ref(r[0], "topic"), "order") << c.name;
    EXPECT_THAT(r[0].description, HasSubstr(c.field)) << c.name;
  }
}

TEST(VdaOrderParse, HugeArraysAndPayloadsAreRefusedBeforeUse) {
  json j = kThree;
  j["nodes"] = json::array();
  for (std::size_t i = 0; i < kMaxOrderNodes + 1; ++i) j["nodes"].push_back(kThree["nodes"][0]);
  Rejection r = MustReject(j);
  EXPECT_EQ(Ref(r[0], "field"), "/nodes");
  EXPECT_THAT(r[0].description, HasSubstr("at most"));

  const std::string big(kMaxMessageBytes + 1, ' ');
  auto parsed = ParseOrder(big, kSelf);
  ASSERT_TRUE(std::holds_alternative<Rejection>(parsed));
  EXPECT_EQ(std::get<Rejection>(parsed)[0].type, "validationError");

  auto not_json = ParseOrder("{\"orderId\":", kSelf);
  ASSERT_TRUE(std::holds_alternative<Rejection>(not_json));
  EXPECT_THAT(std::get<Rejection>(not_json)[0].description, HasSubstr("not valid JSON"));
}

TEST(VdaOrderParse, WellFormedButUnusableOrdersAreOrderErrors) {
  struct Case {
    std::string name;
    std::function<void(json&)> change;
    std::string key, value;
  };
  const std::vector<Case> cases = {
      {"unknown map", [](json& j) { j["nodes"][1]["nodePosition"]["mapId"] = "floor9"; }, "nodeId", "B"},
      {"no position", [](json& j) { j["nodes"][1].erase("nodePosition"); }, "nodeId", "B"},
      {"node action", [](json& j) { j["nodes"][1]["actions"] = json::array({{{"actionType", "pick"}, {"actionId", "p1"}, {"blockingType", "HARD"}}}); },
       "actionId", "p1"},
      {"trajectory", [](json& j) { j["edges"][0]["trajectory"] = {{"degree", 1}, {"knotVector", json::array()}, {"controlPoints", json::array()}}; },
       "field", "/edges/0/trajectory"},
      {"corridor", [](json& j) { j["edges"][0]["corridor"] = {{"leftWidth", 1}, {"rightWidth", 1}}; }, "field", "/edges/0/corridor"},
      {"sequence gap", [](json& j) { j["nodes"][2]["sequenceId"] = 6; }, "nodeId", "C"},
      {"edge count", [](json& j) { j["edges"].erase(1); }, "field", "/edges"},
      {"edge end", [](json& j) { j["edges"][1]["endNodeId"] = "Z"; }, "edgeId", "B-C"},
      {"released after horizon", [](json& j) { j["nodes"][1]["released"] = false; j["edges"][0]["released"] = false; }, "nodeId", "C"},
      {"released edge to horizon node", [](json& j) { j["nodes"][2]["released"] = false; }, "edgeId", "B-C"},
  };
  for (const Case& c : cases) {
    json j = kThree;
    c.change(j);
    const Rejection r = MustReject(j);
    ASSERT_FALSE(r.empty()) << c.name;
    EXPECT_EQ(r[0].type, "orderError") << c.name << ": " << r[0].description;
    EXPECT_EQ(Ref(r[0], "orderId"), "o1") << c.name;
    EXPECT_EQ(Ref(r[0], c.key), c.value) << c.name << ": " << r[0].description;
  }
}

TEST(VdaInstantActions, ParsesAndRejects) {
  json j = {{"headerId", 7}, {"timestamp", "2026-12-16T10:00:00Z"}, {"version", "2.1.0"}, {"manufacturer", "mecanumd"}, {"serialNumber", "robot-1"},
            {"actions", json::array({{{"actionType", "initPosition"}, {"actionId", "i1"}, {"blockingType", "HARD"},
                                      {"actionParameters", json::array({{{"key", "x"}, {"value", 1.5}}})}}})}};
  auto r = ParseInstantActions(j.dump(), kSelf);
  ASSERT_TRUE(std::holds_alternative<InstantActions>(r));
  const InstantActions& ia = std::get<InstantActions>(r);
  ASSERT_EQ(ia.actions.size(), 1u);
  ASSERT_NE(ia.actions[0].Parameter("x"), nullptr);
  EXPECT_DOUBLE_EQ(ia.actions[0].Parameter("x")->get<double>(), 1.5);

  json dup = j;
  dup["actions"].push_back(dup["actions"][0]);
  auto d = ParseInstantActions(dup.dump(), kSelf);
  ASSERT_TRUE(std::holds_alternative<Rejection>(d));
  EXPECT_EQ(Ref(std::get<Rejection>(d)[0], "field"), "/actions/1/actionId");

  json nulled = j;
  nulled["actions"][0]["actionParameters"][0]["value"] = nullptr;
  auto n = ParseInstantActions(nulled.dump(), kSelf);
  ASSERT_TRUE(std::holds_alternative<Rejection>(n));
  EXPECT_EQ(Ref(std::get<Rejection>(n)[0], "topic"), "instantActions");
}

TEST(VdaTopics, LevelRuleAndTimestamp) {
  EXPECT_EQ(mecanumd::VdaTopicLevelRule("robot_1.a:b-c"), "");
  EXPECT_NE(mecanumd::VdaTopicLevelRule("a/b"), "");
  EXPECT_NE(mecanumd::VdaTopicLevelRule("a$"), "");
  EXPECT_NE(mecanumd::VdaTopicLevelRule(""), "");
  EXPECT_EQ(FormatTimestamp(1492256403120), "2017-04-15T11:40:03.120Z");
}
