// The simulated drive: response, encoder model, determinism, lifecycle and
// fault injection; and the drive factory.

#include "core/drive/drive_factory.hpp"
#include "core/drive/sim_drive.hpp"

#include "loop_test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace mecanumd {
namespace {

constexpr double kDt = 0.001;

WheelVector Constant(double value, Eigen::Index n = 4) { return WheelVector::Constant(n, value); }

// Runs `seconds` of Write + Read with a constant command; returns the last feedback.
DriveFeedback RunDrive(SimDrive& drive, const WheelVector& command, double seconds, DriveStatus* status = nullptr) {
  DriveFeedback fb;
  const auto n = static_cast<int>(std::lround(seconds / kDt));
  for (int i = 0; i < n; ++i) {
    drive.Write(command, i * kDt, kDt);
    const DriveStatus s = drive.Read(fb, i * kDt, kDt);
    if (status != nullptr) *status = s;
  }
  return fb;
}

SimDriveSettings NoLimitSettings() {
  SimDriveSettings s;
  s.time_constant_s = 0.02;
  s.max_accel_rad_s2 = 1e9;
  return s;
}

TEST(SimDrive, FirstOrderResponseReachesSixtyThreePercentAfterOneTimeConstant) {
  SimDrive drive(NoLimitSettings(), 4);
  drive.Start();
  const DriveFeedback fb = RunDrive(drive, Constant(10.0), 0.02);
  EXPECT_NEAR(fb.speed_rad_s[0], 10.0 * (1.0 - std::exp(-1.0)), 1e-9);
  EXPECT_EQ(fb.wheel_count, 4);
  const DriveFeedback later = RunDrive(drive, Constant(10.0), 0.3);
  EXPECT_NEAR(later.speed_rad_s[3], 10.0, 1e-5);
}

TEST(SimDrive, MotorAccelerationCeilingLimitsTheResponse) {
  SimDriveSettings s = NoLimitSettings();
  s.max_accel_rad_s2 = 100.0;
  SimDrive drive(s, 4);
  drive.Start();
  const DriveFeedback fb = RunDrive(drive, Constant(50.0), 0.05);
  EXPECT_NEAR(fb.speed_rad_s[0], 5.0, 1e-9);  // 100 rad/s^2 * 0.05 s
}

TEST(SimDrive, PositionIsTheIntegralOfSpeed) {
  SimDriveSettings s = NoLimitSettings();
  s.time_constant_s = 0.0;  // ideal: speed follows the command at once
  SimDrive drive(s, 4);
  drive.Start();
  const DriveFeedback fb = RunDrive(drive, Constant(2.0), 1.0);
  EXPECT_NEAR(fb.position_rad[0], 2.0, 1e-9);
}

TEST(SimDrive, EncoderQuantizationGivesWholeCounts) {
  SimDriveSettings s = NoLimitSettings();
  s.encoder_counts_per_rev = 1024;
  SimDrive drive(s, 4);
  drive.Start();
  const DriveFeedback fb = RunDrive(drive, Constant(3.0), 0.5);
  const double step = 2.0 * std::numbers::pi / 1024;
  const double counts = fb.position_rad[1] / step;
  EXPECT_NEAR(counts, std::round(counts), 1e-6);
  EXPECT_NEAR(fb.speed_rad_s[1], 3.0, step / kDt);  // difference quotient: within one count per cycle
}

TEST(SimDrive, SameSeedGivesTheSameNoiseAndAnotherSeedDoesNot) {
  SimDriveSettings s = NoLimitSettings();
  s.noise_rad_s = 0.1;
  auto sample = [&s](std::uint64_t seed) {
    s.seed = seed;
    SimDrive drive(s, 4);
    drive.Start();
    return RunDrive(drive, Constant(1.0), 0.1).speed_rad_s;
  };
  EXPECT_EQ(sample(42), sample(42));
  EXPECT_NE(sample(42), sample(43));
}

TEST(SimDrive, NoiseHasTheConfiguredStandardDeviation) {
  SimDriveSettings s = NoLimitSettings();
  s.time_constant_s = 0.0;
  s.noise_rad_s = 0.5;
  SimDrive drive(s, 4);
  drive.Start();
  double sum = 0.0;
  double sum2 = 0.0;
  const int n = 20000;
  DriveFeedback fb;
  for (int i = 0; i < n; ++i) {
    drive.Write(Constant(0.0), 0, kDt);
    drive.Read(fb, 0, kDt);
    sum += fb.speed_rad_s[0];
    sum2 += fb.speed_rad_s[0] * fb.speed_rad_s[0];
  }
  EXPECT_NEAR(sum / n, 0.0, 0.02);
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.5, 0.02);
}

TEST(SimDrive, InactiveDriveRefusesCommandsAndDoesNotMove) {
  SimDrive drive(NoLimitSettings(), 4);
  DriveFeedback fb;
  EXPECT_EQ(drive.Write(Constant(5.0), 0, kDt), DriveStatus::kInactive);
  EXPECT_EQ(drive.Read(fb, 0, kDt), DriveStatus::kInactive);
  EXPECT_EQ(fb.speed_rad_s[0], 0.0);
  drive.Start();
  EXPECT_EQ(drive.Write(Constant(5.0), 0, kDt), DriveStatus::kOk);
  EXPECT_TRUE(drive.Stop(std::chrono::milliseconds(10)));
  EXPECT_FALSE(drive.active());
  EXPECT_EQ(drive.Read(fb, 0, kDt), DriveStatus::kInactive);
  EXPECT_EQ(fb.speed_rad_s[0], 0.0);
}

TEST(SimDrive, StalledWheelStaysStillAndIsReportedAfterTheDetectionTime) {
  SimDrive drive(NoLimitSettings(), 4, SimFaultSettings{0.1, 0.5});
  drive.Start();
  drive.InjectFault(WheelIndex{2}, DriveFault::kStalled);
  DriveStatus status = DriveStatus::kOk;
  DriveFeedback fb = RunDrive(drive, Constant(5.0), 0.09, &status);
  EXPECT_EQ(status, DriveStatus::kOk);
  EXPECT_EQ(fb.speed_rad_s[2], 0.0);
  EXPECT_GT(fb.speed_rad_s[1], 4.0);
  fb = RunDrive(drive, Constant(5.0), 0.02, &status);
  EXPECT_EQ(status, DriveStatus::kFault);
  EXPECT_EQ(fb.fault[2], DriveFault::kStalled);
  EXPECT_EQ(fb.fault[1], DriveFault::kNone);
}

TEST(SimDrive, StallIsNotReportedWhileNotCommandedToMove) {
  SimDrive drive(NoLimitSettings(), 4);
  drive.Start();
  drive.InjectFault(WheelIndex{0}, DriveFault::kStalled);
  DriveStatus status = DriveStatus::kOk;
  RunDrive(drive, Constant(0.0), 1.0, &status);
  EXPECT_EQ(status, DriveStatus::kOk);
}

TEST(SimDrive, FrozenEncoderStopsThePositionAndIsReported) {
  SimDrive drive(NoLimitSettings(), 4);
  drive.Start();
  DriveFeedback fb = RunDrive(drive, Constant(5.0), 0.2);
  const double frozen_at = fb.position_rad[3];
  drive.InjectFault(WheelIndex{3}, DriveFault::kEncoderFrozen);
  fb = RunDrive(drive, Constant(5.0), 0.05);
  EXPECT_EQ(fb.position_rad[3], frozen_at);
  EXPECT_GT(fb.position_rad[2], frozen_at);  // the other wheels go on
  fb = RunDrive(drive, Constant(5.0), 0.1);
  EXPECT_EQ(fb.position_rad[3], frozen_at);
  EXPECT_EQ(fb.speed_rad_s[3], 0.0);
  EXPECT_EQ(fb.fault[3], DriveFault::kEncoderFrozen);
}

TEST(SimDrive, DriveErrorIsReportedAtTheNextRead) {
  SimDrive drive(NoLimitSettings(), 4);
  drive.Start();
  drive.InjectFault(WheelIndex{1}, DriveFault::kDriveError);
  DriveFeedback fb;
  drive.Write(Constant(0.0), 0, kDt);
  EXPECT_EQ(drive.Read(fb, 0, kDt), DriveStatus::kFault);
  EXPECT_EQ(fb.fault[1], DriveFault::kDriveError);
  EXPECT_EQ(drive.Write(Constant(0.0), 0, kDt), DriveStatus::kFault);
}

TEST(SimDrive, ClearFaultsClearsUnlessPersistent) {
  SimDrive drive(NoLimitSettings(), 4);
  drive.Start();
  drive.InjectFault(WheelIndex{1}, DriveFault::kDriveError);
  DriveFeedback fb = RunDrive(drive, Constant(0.0), 0.01);
  EXPECT_EQ(fb.fault[1], DriveFault::kDriveError);
  EXPECT_TRUE(drive.ClearFaults());
  DriveStatus status = DriveStatus::kFault;
  fb = RunDrive(drive, Constant(0.0), 0.01, &status);
  EXPECT_EQ(status, DriveStatus::kOk);
  EXPECT_EQ(fb.fault[1], DriveFault::kNone);

  drive.InjectFault(WheelIndex{0}, DriveFault::kDriveError, /*persistent=*/true);
  RunDrive(drive, Constant(0.0), 0.01);
  EXPECT_FALSE(drive.ClearFaults());
  fb = RunDrive(drive, Constant(0.0), 0.01, &status);
  EXPECT_EQ(status, DriveStatus::kFault);
  EXPECT_EQ(fb.fault[0], DriveFault::kDriveError);
  // Removing the injection makes the next clear succeed.
  drive.InjectFault(WheelIndex{0}, DriveFault::kNone);
  EXPECT_TRUE(drive.ClearFaults());
}

TEST(SimDrive, ScriptedFaultAppearsAtItsTimeNotBefore) {
  SimDriveSettings settings = NoLimitSettings();
  settings.faults = {{WheelIndex{2}, DriveFault::kDriveError, 0.05, false}};
  SimDrive drive(settings, 4);
  drive.Start();
  DriveFeedback fb;
  for (int i = 0; i < 50; ++i) {  // t = 0 .. 0.049
    const double t = i * kDt;
    drive.Write(Constant(0.0), t, kDt);
    ASSERT_EQ(drive.Read(fb, t, kDt), DriveStatus::kOk) << "t = " << t;
    ASSERT_EQ(fb.fault[2], DriveFault::kNone) << "t = " << t;
  }
  drive.Write(Constant(0.0), 0.05, kDt);
  EXPECT_EQ(drive.Read(fb, 0.05, kDt), DriveStatus::kFault);
  EXPECT_EQ(fb.fault[2], DriveFault::kDriveError);
  // Not persistent: a clear removes it, and it does not come back.
  EXPECT_TRUE(drive.ClearFaults());
  drive.Write(Constant(0.0), 0.06, kDt);
  EXPECT_EQ(drive.Read(fb, 0.06, kDt), DriveStatus::kOk);
  EXPECT_EQ(fb.fault[2], DriveFault::kNone);
}

TEST(SimDrive, PersistentScriptedStallSurvivesAClear) {
  SimDriveSettings settings = NoLimitSettings();
  settings.faults = {{WheelIndex{1}, DriveFault::kStalled, 0.02, true}};
  SimFaultSettings detection;
  detection.detection_s = 0.01;
  SimDrive drive(settings, 4, detection);
  drive.Start();
  DriveFeedback fb = RunDrive(drive, Constant(5.0), 0.02);  // t = 0 .. 0.019
  EXPECT_EQ(fb.fault[1], DriveFault::kNone);
  EXPECT_GT(fb.speed_rad_s[1], 1.0);
  DriveStatus status = DriveStatus::kOk;
  for (int i = 20; i < 60; ++i) {
    drive.Write(Constant(5.0), i * kDt, kDt);
    status = drive.Read(fb, i * kDt, kDt);
  }
  EXPECT_EQ(status, DriveStatus::kFault);
  EXPECT_EQ(fb.fault[1], DriveFault::kStalled);
  EXPECT_EQ(fb.speed_rad_s[1], 0.0);
  EXPECT_FALSE(drive.ClearFaults());
}

TEST(SimDrive, RejectsAScriptedFaultOnAMissingWheel) {
  SimDriveSettings settings = NoLimitSettings();
  settings.faults = {{WheelIndex{3}, DriveFault::kDriveError, 0.0, false}};
  EXPECT_THROW(SimDrive(settings, 3), std::invalid_argument);
  settings.faults[0] = {WheelIndex{0}, DriveFault::kDriveError, -1.0, false};
  EXPECT_THROW(SimDrive(settings, 3), std::invalid_argument);
}

TEST(SimDrive, InvertedWheelMovesAgainstItsCommandAndTheOthersDoNot) {
  SimDriveSettings settings = NoLimitSettings();
  settings.inverted_wheels = {WheelIndex{1}};
  SimDrive drive(settings, 4);
  drive.Start();
  WheelVector command(4);
  command << 5.0, 6.0, -7.0, 8.0;
  const DriveFeedback fb = RunDrive(drive, command, 0.5);
  EXPECT_NEAR(fb.speed_rad_s[0], 5.0, 1e-4);
  EXPECT_NEAR(fb.speed_rad_s[1], -6.0, 1e-4);  // the swapped motor
  EXPECT_NEAR(fb.speed_rad_s[2], -7.0, 1e-4);
  EXPECT_NEAR(fb.speed_rad_s[3], 8.0, 1e-4);
  EXPECT_LT(fb.position_rad[1], -2.0);  // about -6 rad/s for 0.5 s, less the lag
  EXPECT_GT(fb.position_rad[0], 2.0);
}

TEST(SimDrive, RejectsAnInvertedWheelBeyondTheWheelCount) {
  SimDriveSettings settings = NoLimitSettings();
  settings.inverted_wheels = {WheelIndex{3}};
  EXPECT_THROW(SimDrive(settings, 3), std::invalid_argument);
  EXPECT_NO_THROW(SimDrive(settings, 4));
}

TEST(SimDrive, RejectsBadConstruction) {
  EXPECT_THROW(SimDrive(SimDriveSettings{}, 0), std::invalid_argument);
  EXPECT_THROW(SimDrive(SimDriveSettings{}, kMaxWheels + 1), std::invalid_argument);
  SimDriveSettings s;
  s.max_accel_rad_s2 = 0.0;
  EXPECT_THROW(SimDrive(s, 4), std::invalid_argument);
}

TEST(DriveFactory, MakesTheSimulatedDriveForKindSim) {
  const RobotConfig config = testing::PaperConfig();
  const auto drive = MakeDrive(config);
  ASSERT_NE(drive, nullptr);
  EXPECT_EQ(drive->kind(), "sim");
}

TEST(DriveFactory, UnknownKindNamesTheFieldAndTheKnownKinds) {
  RobotConfig config = testing::PaperConfig();
  config.drive.kind = "canbus";
  try {
    (void)MakeDrive(config);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("/drive/kind"), std::string::npos) << message;
    EXPECT_NE(message.find("\"sim\""), std::string::npos) << message;
    EXPECT_NE(message.find("\"socketcan\""), std::string::npos) << message;
    EXPECT_NE(message.find("canbus"), std::string::npos) << message;
  }
}

}  // namespace
}  // namespace mecanumd
