// What a black-box test cannot reach: a full command queue is 503 and
// changes nothing. The loop runs in stepping mode and is not stepped, so its
// queue fills.

#include "core/config/config_json.hpp"
#include "core/drive/drive_factory.hpp"
#include "core/loop/control_loop.hpp"
#include "server/command_service.hpp"
#include "server/config_store.hpp"
#include "tests/server/support/mecanumd_process.hpp"

#include <gtest/gtest.h>

namespace mecanumd::server_test {
namespace {

using nlohmann::json;
using server::ApiError;

TEST(CommandService, FullQueueIs503QueueFullAndPatchChangesNothing) {
  const RobotConfig config = LoadConfigFile(SourceDir() + "/config/paper_mecanum.json");
  ControlLoop loop(config, MakeDrive(config));
  loop.Start();
  server::ConfigStore store(config);
  server::CommandService commands(loop, store);

  std::size_t accepted = 0;
  std::optional<ApiError> error;
  for (std::size_t i = 0; i < kCommandQueueCapacity + 1 && !error; ++i) {
    auto r = commands.Twist(json{{"vx", 0.1}}, 0);
    if (auto* e = std::get_if<ApiError>(&r)) error = *e;
    else ++accepted;
  }
  ASSERT_TRUE(error);
  EXPECT_EQ(accepted, kCommandQueueCapacity);
  EXPECT_EQ(error->status, 503);
  EXPECT_EQ(error->code, "queue_full");
  auto stop = commands.Stop(0);
  ASSERT_TRUE(std::holds_alternative<ApiError>(stop));
  EXPECT_EQ(std::get<ApiError>(stop).status, 503);

  // A live-limits patch that cannot be handed to the loop is refused whole.
  auto patch = store.Patch(json{{"limits", {{"watchdog_s", 0.3}}}}, loop);
  ASSERT_TRUE(std::holds_alternative<ApiError>(patch));
  EXPECT_EQ(std::get<ApiError>(patch).code, "queue_full");
  EXPECT_EQ(store.config().limits.watchdog_s, config.limits.watchdog_s);

  // One cycle drains the queue; commands are accepted again.
  loop.Step(0.001);
  EXPECT_TRUE(std::holds_alternative<server::Ok>(commands.Stop(0)));
  EXPECT_TRUE(loop.Shutdown());
}

TEST(CommandService, MotionRefusedWhileEStoppedNamesTheFix) {
  const RobotConfig config = LoadConfigFile(SourceDir() + "/config/paper_mecanum.json");
  ControlLoop loop(config, MakeDrive(config));
  loop.Start();
  server::ConfigStore store(config);
  server::CommandService commands(loop, store);
  ASSERT_TRUE(std::holds_alternative<server::Ok>(commands.EStop(0)));
  loop.Step(0.001);
  auto r = commands.Wheels(json{{"wheel_speeds_rad_s", {1, 1, 1, 1}}}, 0);
  ASSERT_TRUE(std::holds_alternative<ApiError>(r));
  EXPECT_EQ(std::get<ApiError>(r).status, 409);
  EXPECT_NE(std::get<ApiError>(r).message.find("DELETE /api/v1/estop"), std::string::npos);
  EXPECT_TRUE(loop.Shutdown());
}

}  // namespace
}  // namespace mecanumd::server_test
