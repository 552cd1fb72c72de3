// Planned motion figures (a program that prints, not a test):
//  1. planning time (path + TOPP-RA profile, then sampling at 1 kHz) for 2, 20
//     and 200 waypoints;
//  2. the loop's cost per cycle (ControlLoop::Step in stepping mode on the
//     simulated drive) while tracking a plan, next to streaming twists, in
//     one run on this machine;
//  3. executed against planned duration (stepping mode, simulated drive).
//
//   build/release/bench/motion_bench

#include "core/config/config_json.hpp"
#include "core/drive/sim_drive.hpp"
#include "core/loop/control_loop.hpp"
#include "core/loop/plan_submit.hpp"
#include "core/motion/planner.hpp"
#include "core/motion/trajectory.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <string>
#include <vector>

using namespace mecanumd;
using Clock = std::chrono::steady_clock;

namespace {

RobotConfig Paper() { return LoadConfigFile(std::string(MECANUMD_SOURCE_DIR) + "/config/paper_mecanum.json"); }

motion::WheelLimitSet Limits(const RobotConfig& c, double scale) {
  const auto m = static_cast<Eigen::Index>(c.wheels.size());
  WheelVector speed(m), accel(m);
  for (Eigen::Index i = 0; i < m; ++i) {
    speed[i] = c.wheels[static_cast<std::size_t>(i)].max_wheel_speed_rad_s;
    accel[i] = c.wheel_limits[static_cast<std::size_t>(i)].max_accel_rad_s2;
  }
  return motion::ScaledLimits(speed, accel, scale);
}

// A random walk of `n` waypoints, 0.5..1.5 m apart, turning up to 90 degrees.
motion::PathRequest Walk(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> step(0.5, 1.5), turn(-std::numbers::pi / 2, std::numbers::pi / 2);
  motion::PathRequest r;
  r.heading = motion::HeadingMode::kPath;
  double x = 0, y = 0, dir = 0;
  for (std::size_t i = 0; i < n; ++i) {
    dir += turn(rng);
    const double d = step(rng);
    x += d * std::cos(dir);
    y += d * std::sin(dir);
    r.waypoints.push_back({x, y, {}});
  }
  return r;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

void PlanningTime(const RobotConfig& config) {
  const ChassisKinematics kin(config.wheels);
  const motion::WheelLimitSet lim = Limits(config, 0.9);
  motion::Trajectory traj(std::size_t{1} << 19);
  std::printf("== planning time (median of runs; path + profile, then sampling at 1 kHz) ==\n");
  std::printf("%10s %10s %8s %12s %12s %12s %10s\n", "waypoints", "length_m", "grid", "plan_ms", "sample_ms", "duration_s", "runs");
  for (std::size_t n : {2u, 20u, 200u}) {
    const motion::PathRequest req = Walk(n, 7);
    const int runs = n >= 200 ? 5 : 21;
    std::vector<double> plan_ms, sample_ms;
    motion::Plan plan = motion::MakePlan(kin, lim, {}, req);
    for (int i = 0; i < runs; ++i) {
      auto t0 = Clock::now();
      plan = motion::MakePlan(kin, lim, {}, req);
      auto t1 = Clock::now();
      traj.Fill(plan.path, plan.profile, 1e-3);
      auto t2 = Clock::now();
      plan_ms.push_back(Ms(t1 - t0));
      sample_ms.push_back(Ms(t2 - t1));
    }
    std::printf("%10zu %10.1f %8zu %12.2f %12.2f %12.2f %10d\n", n, plan.path.length(), plan.profile.s.size(), Median(plan_ms),
                Median(sample_ms), plan.duration_s(), runs);
  }
}

struct Rig {
  RobotConfig config = Paper();
  std::unique_ptr<ControlLoop> loop;
  Rig() {
    config.loop.realtime.enabled = false;
    loop = std::make_unique<ControlLoop>(config, std::make_unique<SimDrive>(config.drive.sim, config.wheels.size()));
    loop->Start();
  }
};

// Median and p99 of Step() over `cycles`, with `feed` called before each.
template <typename Feed>
std::pair<double, double> StepCost(ControlLoop& loop, int cycles, Feed feed) {
  std::vector<double> us;
  us.reserve(static_cast<std::size_t>(cycles));
  for (int i = 0; i < cycles; ++i) {
    feed(i);
    const auto t0 = Clock::now();
    loop.Step(1e-3);
    us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
  }
  std::sort(us.begin(), us.end());
  return {us[us.size() / 2], us[us.size() * 99 / 100]};
}

void LoopCost() {
  std::printf("\n== loop cost per cycle (ControlLoop::Step, stepping mode, simulated drive, same run) ==\n");
  constexpr int kCycles = 4000;
  // Streaming twists: a world-frame twist re-sent every 20 cycles (50 Hz), as a joystick client does.
  Rig twist_rig;
  Command twist;
  twist.kind = CommandKind::kTwist;
  twist.frame = Frame::kWorld;
  twist.twist = {0.3, 0.5, 0.2};
  const auto [twist_p50, twist_p99] = StepCost(*twist_rig.loop, kCycles, [&](int i) {
    if (i % 20 == 0) (void)twist_rig.loop->TrySubmit(twist);
  });
  // Tracking a plan (square, 1 m, fixed heading) over the same number of cycles.
  Rig plan_rig;
  motion::PathRequest square;
  square.waypoints = {{1, 0, {}}, {1, 1, {}}, {0, 1, {}}, {0, 0, {}}};
  square.heading = motion::HeadingMode::kFixed;
  const motion::Plan plan = motion::MakePlan(plan_rig.loop->kinematics(), Limits(plan_rig.config, 0.9), {}, square);
  (void)SubmitPlan(*plan_rig.loop, plan, PlanKind::kPath, 0);
  const auto [plan_p50, plan_p99] = StepCost(*plan_rig.loop, kCycles, [](int) {});
  const Telemetry t = plan_rig.loop->ReadTelemetry();
  std::printf("%-22s %10s %10s\n", "", "p50_us", "p99_us");
  std::printf("%-22s %10.2f %10.2f\n", "streaming twists", twist_p50, twist_p99);
  std::printf("%-22s %10.2f %10.2f   (plan state %d after %d cycles)\n", "tracking a plan", plan_p50, plan_p99,
              static_cast<int>(t.plan.state), kCycles);
  std::printf("ratio tracking / twists: p50 %.2f, p99 %.2f\n", plan_p50 / twist_p50, plan_p99 / twist_p99);
}

void ExecutedVsPlanned() {
  std::printf("\n== executed vs planned duration (stepping mode at 1 kHz, simulated drive, tau 20 ms) ==\n");
  std::printf("%-22s %12s %12s %10s %12s %12s\n", "plan", "planned_s", "executed_s", "ratio", "max_err_m", "max_err_rad");
  struct Case {
    const char* name;
    motion::PathRequest request;
  };
  std::vector<Case> cases;
  cases.push_back({"goto (2, 1, 1.5)", motion::GotoRequest(2.0, 1.0, 1.5)});
  motion::PathRequest square;
  square.waypoints = {{1, 0, {}}, {1, 1, {}}, {0, 1, {}}, {0, 0, {}}};
  square.heading = motion::HeadingMode::kFixed;
  cases.push_back({"square 1 m", square});
  motion::PathRequest eight;
  eight.heading = motion::HeadingMode::kPath;
  for (int i = 1; i <= 16; ++i) {
    const double t = 2 * std::numbers::pi * i / 16;
    eight.waypoints.push_back({std::sin(t), std::sin(t) * std::cos(t), {}});
  }
  cases.push_back({"figure eight", eight});
  cases.push_back({"strafe while turning", motion::GotoRequest(0.0, 1.5, std::numbers::pi)});
  cases.push_back({"20-waypoint walk", Walk(20, 7)});
  for (const Case& c : cases) {
    Rig rig;
    const motion::Plan plan = motion::MakePlan(rig.loop->kinematics(), Limits(rig.config, 0.9), {}, c.request);
    (void)SubmitPlan(*rig.loop, plan, PlanKind::kPath, 0);
    Telemetry t;
    for (int i = 0; i < 200000; ++i) {
      rig.loop->Step(1e-3);
      t = rig.loop->ReadTelemetry();
      if (i > 2 && t.plan.state != PlanState::kRunning && t.plan.state != PlanState::kSettling) break;
    }
    std::printf("%-22s %12.3f %12.3f %10.3f %12.4f %12.4f   %s\n", c.name, plan.duration_s(), t.plan.elapsed_s,
                t.plan.elapsed_s / plan.duration_s(), t.plan.max_error_xy_m, t.plan.max_error_theta_rad,
                t.plan.state == PlanState::kCompleted ? "completed" : "NOT completed");
  }
}

}  // namespace

int main() {
  const RobotConfig config = Paper();
  PlanningTime(config);
  LoopCost();
  ExecutedVsPlanned();
  return 0;
}
