// The published messages: required fields and values from the real geometry.
// (Schema validity of every message is checked against the official
// schemas with ajv in tests/fleet.)

#include "core/config/config_json.hpp"
#include "core/fleet/vda_json.hpp"
#include "core/kinematics/feasible_region.hpp"
#include "tests/core/fleet/fleet_test_support.hpp"

#include <gtest/gtest.h>

using namespace mecanumd;
using namespace mecanumd::fleet;
using namespace mecanumd::fleet::test;

TEST(VdaJson, StateCarriesTheOrderAndTheSafetyState) {
  OrderMachine m;
  ASSERT_EQ(m.Accept(MustParse(OrderJson("o1", 0, {{"A", 0, 0}, {"B", 1, 0}})), {0, 0, 0}).outcome, OrderMachine::Outcome::kAcceptedNew);
  StateInputs in;
  in.header = {5, "2026-12-16T10:00:00.000Z", "mecanumd", "robot-1"};
  in.order = &m;
  in.pose = {0.25, 0.0, 7.0};
  in.map_id = "floor1";
  in.driving = true;
  in.estop = "REMOTE";
  in.errors.push_back({"driveFault", "FATAL", {{"wheel", "fl"}}, "stalled", ""});
  const auto j = StateJson(in);
  EXPECT_EQ(j["headerId"], 5);
  EXPECT_EQ(j["version"], "2.1.0");
  EXPECT_EQ(j["orderId"], "o1");
  EXPECT_EQ(j["lastNodeId"], "A");
  EXPECT_EQ(j["nodeStates"].size(), 1u);
  EXPECT_EQ(j["edgeStates"][0]["edgeId"], "A-B");
  EXPECT_EQ(j["safetyState"]["eStop"], "REMOTE");
  EXPECT_EQ(j["errors"][0]["errorType"], "driveFault");
  EXPECT_EQ(j["errors"][0]["errorLevel"], "FATAL");
  EXPECT_LE(std::abs(j["agvPosition"]["theta"].get<double>()), M_PI);  // wrapped
  EXPECT_TRUE(j["driving"].get<bool>());
}

TEST(VdaJson, FactsheetFromTheRealGeometry) {
  const RobotConfig config = LoadConfigFile(std::string(MECANUMD_SOURCE_DIR) + "/config/paper_mecanum.json");
  const ChassisKinematics kin(config.wheels);
  FactsheetInputs in;
  in.header = {1, "2026-12-16T10:00:00.000Z", "mecanumd", "robot-1"};
  in.series_name = "mecanumd";
  in.wheel_width_m = 0.04;
  const auto j = FactsheetJson(in, kin, config.wheel_limits, config.limits);
  EXPECT_EQ(j["typeSpecification"]["agvKinematic"], "OMNI");
  ASSERT_EQ(j["agvGeometry"]["wheelDefinitions"].size(), config.wheels.size());
  EXPECT_DOUBLE_EQ(j["agvGeometry"]["wheelDefinitions"][0]["diameter"].get<double>(), 2 * config.wheels[0].radius_m);
  // speedMax is the farthest vertex of the feasible (vx, vy) polygon at wz = 0; forward alone is below it or equal.
  const double forward = MaxTwistAlong(kin, BodyTwist{0.0, 1.0, 0.0}).scale;
  EXPECT_GE(j["physicalParameters"]["speedMax"].get<double>(), forward - 1e-9);
  EXPECT_GT(j["physicalParameters"]["accelerationMax"].get<double>(), 0.0);
  bool has_cancel = false;
  for (const auto& a : j["protocolFeatures"]["agvActions"]) has_cancel |= a["actionType"] == "cancelOrder";
  EXPECT_TRUE(has_cancel);
}
