// The order state machine: acceptance (Figure 8), traversal, stitching of
// updates, the rejections that change nothing.

#include "core/fleet/order_machine.hpp"
#include "tests/core/fleet/fleet_test_support.hpp"

#include <gtest/gtest.h>

using namespace mecanumd;
using namespace mecanumd::fleet;
using namespace mecanumd::fleet::test;

namespace {

std::vector<std::string> NodeIds(const OrderMachine& m) {
  std::vector<std::string> out;
  for (const auto& n : m.node_states()) out.push_back(n.node_id + (n.released ? "" : "?"));
  return out;
}
std::vector<std::string> EdgeIds(const OrderMachine& m) {
  std::vector<std::string> out;
  for (const auto& e : m.edge_states()) out.push_back(e.edge_id + (e.released ? "" : "?"));
  return out;
}

using V = std::vector<std::string>;
const Pose2d kOrigin{0.0, 0.0, 0.0};

}  // namespace

TEST(OrderMachine, NewOrderTraversesFirstNodeThenEachInTurn) {
  OrderMachine m;
  auto r = m.Accept(MustParse(OrderJson("o1", 0, {{"A", 0, 0}, {"B", 1, 0}, {"C", 1, 1}})), kOrigin);
  ASSERT_EQ(r.outcome, OrderMachine::Outcome::kAcceptedNew);
  EXPECT_EQ(m.last_node_id(), "A");
  EXPECT_EQ(m.last_node_sequence_id(), 0u);
  EXPECT_EQ(NodeIds(m), (V{"B", "C"}));
  EXPECT_EQ(EdgeIds(m), (V{"A-B", "B-C"}));
  EXPECT_TRUE(m.Active());

  EXPECT_EQ(m.Advance({0.5, 0.0, 0.0}), 0);  // on the edge
  EXPECT_EQ(EdgeIds(m), (V{"A-B", "B-C"}));
  EXPECT_EQ(m.Advance({0.95, 0.02, 0.0}), 1);  // within 0.1 m of B
  EXPECT_EQ(m.last_node_id(), "B");
  EXPECT_EQ(m.last_node_sequence_id(), 2u);
  EXPECT_EQ(NodeIds(m), (V{"C"}));
  EXPECT_EQ(EdgeIds(m), (V{"B-C"}));
  EXPECT_EQ(m.Advance({1.0, 1.0, 0.0}), 1);
  EXPECT_EQ(m.last_node_id(), "C");
  EXPECT_EQ(m.last_node_sequence_id(), 4u);
  EXPECT_TRUE(m.node_states().empty());
  EXPECT_TRUE(m.edge_states().empty());
  EXPECT_FALSE(m.Active());
}

TEST(OrderMachine, NodesAreTraversedInOrderOnly) {
  OrderMachine m;
  ASSERT_EQ(m.Accept(MustParse(OrderJson("o1", 0, {{"A", 0, 0}, {"B", 1, 0}, {"C", 2, 0}})), kOrigin).outcome, OrderMachine::Outcome::kAcceptedNew);
  EXPECT_EQ(m.Advance({2.0, 0.0, 0.0}), 0);  // at C, B not yet passed
  EXPECT_EQ(m.last_node_id(), "A");
}

TEST(OrderMachine, FirstNodeMustBeTriviallyReachable) {
  OrderMachine m;
  auto r = m.Accept(MustParse(OrderJson("o1", 0, {{"A", 5, 5}, {"B", 6, 5}})), kOrigin);
  ASSERT_EQ(r.outcome, OrderMachine::Outcome::kRejected);
  EXPECT_EQ(r.errors[0].type, "orderError");
  EXPECT_TRUE(m.order_id().empty());
  EXPECT_TRUE(m.node_states().empty());
  ASSERT_EQ(m.order_errors().size(), 1u);  // reported until an order is accepted
  ASSERT_EQ(m.Accept(MustParse(OrderJson("o2", 0, {{"A", 0, 0}, {"B", 1, 0}})), kOrigin).outcome, OrderMachine::Outcome::kAcceptedNew);
  EXPECT_TRUE(m.order_errors().empty());
}

TEST(OrderMachine, NodeThetaIsPartOfTheDeviationRange) {
  OrderMachine m;
  auto j = OrderJson("o1", 0, {{"A", 0, 0}, {"B", 1, 0}});
  j["nodes"][1]["nodePosition"]["theta"] = 1.5;
  j["nodes"][1]["nodePosition"]["allowedDeviationTheta"] = 0.2;
  ASSERT_EQ(m.Accept(MustParse(j), kOrigin).outcome, OrderMachine::Outcome::kAcceptedNew);
  EXPECT_EQ(m.Advance({1.0, 0.0, 0.0}), 0);
  EXPECT_EQ(m.Advance({1.0, 0.0, 1.4}), 1);
}

TEST(OrderMachine, UpdateStitchesAtTheDecisionPointAndReplacesTheHorizon) {
  OrderMachine m;
  // Base A-B-C, horizon D-E.
  ASSERT_EQ(m.Accept(MustParse(OrderJson("o1", 0, {{"A", 0, 0}, {"B", 1, 0}, {"C", 2, 0}, {"D", 3, 0, false}, {"E", 4, 0, false}})), kOrigin).outcome,
            OrderMachine::Outcome::kAcceptedNew);
  EXPECT_EQ(NodeIds(m), (V{"B", "C", "D?", "E?"}));
  EXPECT_EQ(EdgeIds(m), (V{"A-B", "B-C", "C-D?", "D-E?"}));
  EXPECT_FALSE(m.NewBaseRequest());
  ASSERT_EQ(m.Advance({1, 0, 0}), 1);
  EXPECT_TRUE(m.NewBaseRequest());  // on the last base edge with a horizon waiting

  // Update from C (seq 4): releases D, new horizon F.
  auto update = OrderJson("o1", 1, {{"C", 2, 0}, {"D", 3, 0}, {"F", 3, 1, false}}, 4);
  auto r = m.Accept(MustParse(update), {1, 0, 0});
  ASSERT_EQ(r.outcome, OrderMachine::Outcome::kAcceptedUpdate);
  EXPECT_EQ(m.order_update_id(), 1u);
  EXPECT_EQ(NodeIds(m), (V{"C", "D", "F?"}));
  EXPECT_EQ(EdgeIds(m), (V{"B-C", "C-D", "D-F?"}));
  EXPECT_EQ(m.last_node_id(), "B");

  // The same update again is ignored; an older one is an orderUpdateError and changes nothing.
  EXPECT_EQ(m.Accept(MustParse(update), {1, 0, 0}).outcome, OrderMachine::Outcome::kIgnoredDuplicate);
  auto old = m.Accept(MustParse(OrderJson("o1", 0, {{"C", 2, 0}, {"D", 3, 0}}, 4)), {1, 0, 0});
  ASSERT_EQ(old.outcome, OrderMachine::Outcome::kRejected);
  EXPECT_EQ(old.errors[0].type, "orderUpdateError");
  EXPECT_EQ(NodeIds(m), (V{"C", "D", "F?"}));
}

TEST(OrderMachine, UpdateNotAtTheDecisionPointIsRefused) {
  OrderMachine m;
  ASSERT_EQ(m.Accept(MustParse(OrderJson("o1", 0, {{"A", 0, 0}, {"B", 1, 0}, {"C", 2, 0}})), kOrigin).outcome, OrderMachine::Outcome::kAcceptedNew);
  auto r = m.Accept(MustParse(OrderJson("o1", 1, {{"B", 1, 0}, {"X", 1, 1}}, 2)), kOrigin);
  ASSERT_EQ(r.outcome, OrderMachine::Outcome::kRejected);
  EXPECT_EQ(r.errors[0].type, "orderUpdateError");
  EXPECT_EQ(m.order_update_id(), 0u);
  EXPECT_EQ(NodeIds(m), (V{"B", "C"}));
}

TEST(OrderMachine, UpdateOfACompletedOrderContinuesFromTheLastNode) {
  OrderMachine m;
  ASSERT_EQ(m.Accept(MustParse(OrderJson("o1", 0, {{"A", 0, 0}, {"B", 1, 0}})), kOrigin).outcome, OrderMachine::Outcome::kAcceptedNew);
  ASSERT_EQ(m.Advance({1, 0, 0}), 1);
  EXPECT_FALSE(m.Active());
  // Wrong sequence id for B.
  EXPECT_EQ(m.Accept(MustParse(OrderJson("o1", 1, {{"B", 1, 0}, {"C", 2, 0}}, 4)), {1, 0, 0}).outcome, OrderMachine::Outcome::kRejected);
  auto r = m.Accept(MustParse(OrderJson("o1", 1, {{"B", 1, 0}, {"C", 2, 0}}, 2)), {1, 0, 0});
  ASSERT_EQ(r.outcome, OrderMachine::Outcome::kAcceptedUpdate);
  EXPECT_EQ(NodeIds(m), (V{"C"}));
  EXPECT_EQ(EdgeIds(m), (V{"B-C"}));
}

TEST(OrderMachine, NewOrderWhileActiveOrWhenNotAllowedIsRefused) {
  OrderMachine m;
  ASSERT_EQ(m.Accept(MustParse(OrderJson("o1", 0, {{"A", 0, 0}, {"B", 1, 0}})), kOrigin).outcome, OrderMachine::Outcome::kAcceptedNew);
  auto busy = m.Accept(MustParse(OrderJson("o2", 0, {{"A", 0, 0}, {"B", 1, 0}})), kOrigin);
  ASSERT_EQ(busy.outcome, OrderMachine::Outcome::kRejected);
  EXPECT_EQ(busy.errors[0].type, "orderError");
  EXPECT_EQ(m.order_id(), "o1");

  m.ClearRoute();  // cancelOrder
  EXPECT_FALSE(m.Active());
  EXPECT_EQ(m.order_id(), "o1");
  auto estop = m.Accept(MustParse(OrderJson("o2", 0, {{"A", 0, 0}, {"B", 1, 0}})), kOrigin, "the e-stop is latched");
  ASSERT_EQ(estop.outcome, OrderMachine::Outcome::kRejected);
  EXPECT_EQ(estop.errors[0].description, "the e-stop is latched");
  EXPECT_EQ(m.Accept(MustParse(OrderJson("o2", 0, {{"A", 0, 0}, {"B", 1, 0}})), kOrigin).outcome, OrderMachine::Outcome::kAcceptedNew);
}

TEST(OrderMachine, ActionStatesLifecycleAndBound) {
  OrderMachine m;
  Action a{"startPause", "p1", "", BlockingType::kHard, {}};
  m.AddAction(a, ActionStatus::kRunning);
  EXPECT_TRUE(m.Active());  // a running action
  m.SetActionStatus("p1", ActionStatus::kFinished);
  EXPECT_FALSE(m.Active());
  for (int i = 0; i < 40; ++i) {
    Action b{"stateRequest", "s" + std::to_string(i), "", BlockingType::kNone, {}};
    m.AddAction(b, ActionStatus::kFinished);
  }
  EXPECT_EQ(m.action_states().size(), kMaxActionStates);
  EXPECT_EQ(m.action_states().back().action_id, "s39");
}

TEST(OrderMachine, AFastPassBetweenTwoSamplesStillTraversesTheNode) {
  OrderMachine m;
  ASSERT_EQ(m.Accept(MustParse(OrderJson("o1", 0, {{"A", 0, 0}, {"B", 1, 0}, {"C", 2, 0}})), kOrigin).outcome, OrderMachine::Outcome::kAcceptedNew);
  // Neither sample is within 0.1 m of B, the move between them passes 0.05 m from it.
  EXPECT_EQ(m.Advance({0.8, 0.05, 0.0}, {1.2, 0.05, 0.0}), 1);
  EXPECT_EQ(m.last_node_id(), "B");
  // A move that passes 0.3 m away does not.
  EXPECT_EQ(m.Advance({1.8, 0.3, 0.0}, {2.2, 0.3, 0.0}), 0);
}
