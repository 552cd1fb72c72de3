// The optional event logger: drains the loop's events on its own thread and
// writes one line per event through spdlog.

#include "core/loop/event_logger.hpp"
#include "core/loop/names.hpp"

#include "loop_test_support.hpp"

#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include <sstream>

namespace mecanumd {
namespace {

using testing::MakeLoopOnSim;
using testing::PaperConfig;
using testing::SimpleCommand;
using testing::TwistCommand;

TEST(EventLogger, LogsLoopEventsByNameFromItsOwnThread) {
  auto made = MakeLoopOnSim(PaperConfig());
  ControlLoop& loop = *made.loop;
  loop.Start();
  std::ostringstream out;
  auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(out);
  auto logger = std::make_shared<spdlog::logger>("loop_events", sink);

  ASSERT_TRUE(loop.TrySubmit(TwistCommand(0.5, 0.0, 0.0)));
  for (int i = 0; i < 10; ++i) loop.Step(0.001);
  ASSERT_TRUE(loop.TrySubmit(SimpleCommand(CommandKind::kEStop)));  // the latch, applied before the queue
  ASSERT_TRUE(loop.TrySubmit(TwistCommand(0.5, 0.0, 0.0)));           // rejected: the e-stop is latched
  loop.Step(0.001);
  ASSERT_TRUE(loop.TrySubmit(SimpleCommand(CommandKind::kEStopClear)));
  for (int i = 0; i < 10; ++i) loop.Step(0.001);
  made.drive->InjectFault(WheelIndex{2}, DriveFault::kDriveError);
  loop.Step(0.001);

  EventLogger events(loop, logger, EventLogger::Options{std::chrono::milliseconds(5), std::chrono::milliseconds(1000)});
  events.Stop();
  logger->flush();
  const std::string text = out.str();
  EXPECT_NE(text.find("e-stop latched"), std::string::npos) << text;
  EXPECT_NE(text.find("command rejected"), std::string::npos) << text;
  EXPECT_NE(text.find("e-stop cleared"), std::string::npos) << text;
  EXPECT_NE(text.find("drive fault on wheel 2 (drive_error)"), std::string::npos) << text;
  EXPECT_EQ(events.events_seen(), 4U);
}

TEST(EventLogger, NamesEveryEventKindAndFault) {
  EXPECT_EQ(LoopEventName(LoopEventKind::kWatchdogFired), "watchdog_fired");
  EXPECT_EQ(LoopEventName(LoopEventKind::kOverrun), "overrun");
  EXPECT_EQ(DriveFaultName(DriveFault::kEncoderFrozen), "encoder_frozen");
  EXPECT_EQ(DriveFaultName(DriveFault::kNone), "");
}

}  // namespace
}  // namespace mecanumd
