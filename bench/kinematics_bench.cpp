// One control step's kinematics for a 4-wheel base, as the loop runs it every
// cycle: forward kinematics and odometry on the measured wheel speeds, then
// inverse kinematics and uniform saturation of the command. Plus the pieces
// alone, and a run that counts heap allocations per step (must be 0).
//
// This binary replaces the global operator new/delete with counting versions:
// keep it a binary of its own.
//
//   build/release/bench/kinematics_bench --benchmark_min_time=0.5

#include "core/config/config_json.hpp"
#include "core/kinematics/feasible_region.hpp"
#include "core/kinematics/kinematics.hpp"
#include "core/kinematics/odometry.hpp"
#include "core/kinematics/saturation.hpp"

#include <benchmark/benchmark.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <random>
#include <string>

// ---- counting allocator (every form of global new; delete frees) ----------
// noinline: GCC otherwise inlines delete's free() next to a builtin new and
// reports a (false) -Wmismatched-new-delete.

namespace {
std::atomic<std::uint64_t> g_allocations{0};

void* CountedAlloc(std::size_t bytes) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(bytes == 0 ? 1 : bytes);
}
void* CountedAlignedAlloc(std::size_t bytes, std::align_val_t align) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  const auto a = static_cast<std::size_t>(align);
  const std::size_t rounded = (bytes + a - 1) / a * a;  // aligned_alloc wants a multiple
  return std::aligned_alloc(a, rounded == 0 ? a : rounded);
}
void* OrThrow(void* p) {
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
}  // namespace

[[gnu::noinline]] void* operator new(std::size_t n) { return OrThrow(CountedAlloc(n)); }
[[gnu::noinline]] void* operator new[](std::size_t n) { return OrThrow(CountedAlloc(n)); }
[[gnu::noinline]] void* operator new(std::size_t n, const std::nothrow_t&) noexcept { return CountedAlloc(n); }
[[gnu::noinline]] void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { return CountedAlloc(n); }
[[gnu::noinline]] void* operator new(std::size_t n, std::align_val_t a) { return OrThrow(CountedAlignedAlloc(n, a)); }
[[gnu::noinline]] void* operator new[](std::size_t n, std::align_val_t a) { return OrThrow(CountedAlignedAlloc(n, a)); }
[[gnu::noinline]] void* operator new(std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept { return CountedAlignedAlloc(n, a); }
[[gnu::noinline]] void* operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept { return CountedAlignedAlloc(n, a); }
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete[](void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

// ---- the step --------------------------------------------------------------

namespace {

using namespace mecanumd;

constexpr double kDt_s = 1e-3;  // 1 kHz loop
constexpr std::size_t kCommands = 64;

const ChassisKinematics& PaperKinematics() {
  static const ChassisKinematics kin(LoadConfigFile(std::string(MECANUMD_SOURCE_DIR) + "/config/paper_mecanum.json").wheels);
  return kin;
}

// Varied commands (a quarter of them over the limits) so nothing is constant-folded.
const std::array<BodyTwist, kCommands>& Commands() {
  static const std::array<BodyTwist, kCommands> commands = [] {
    std::array<BodyTwist, kCommands> c{};
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> v(-2.0, 2.0);
    std::uniform_real_distribution<double> wz(-4.0, 4.0);
    for (BodyTwist& t : c) t = {wz(rng), v(rng), v(rng)};
    return c;
  }();
  return commands;
}

// One cycle's kinematics. `measured` is what the drive read back; the return
// value is what the loop writes to the drive.
WheelVector ControlStep(const ChassisKinematics& kin, Odometry& odometry, const WheelVector& measured,
                        const BodyTwist& command_B) {
  const ForwardResult fk = kin.Forward(measured);           // FK: V_b = F u, residual
  odometry.Update(fk.twist, kDt_s);                          // MR 13.4 exact integration
  const SaturatedTwist sat = SaturateTwist(kin, command_B);  // IK u = H(0) V_b, then uniform k
  return sat.wheels.wheel_speed_rad_s;
}

void BM_ControlStep(benchmark::State& state) {
  const ChassisKinematics& kin = PaperKinematics();
  const auto& commands = Commands();
  Odometry odometry;
  WheelVector wheels = WheelVector::Zero(4);
  std::size_t i = 0;
  for (auto _ : state) {
    // An ideal drive: the speeds written last cycle are the ones measured now.
    wheels = ControlStep(kin, odometry, wheels, commands[i++ % kCommands]);
    benchmark::DoNotOptimize(wheels.data());
  }
  benchmark::DoNotOptimize(odometry.pose());
}
BENCHMARK(BM_ControlStep);

void BM_ControlStepAllocations(benchmark::State& state) {
  const ChassisKinematics& kin = PaperKinematics();
  const auto& commands = Commands();
  Odometry odometry;
  WheelVector wheels = WheelVector::Zero(4);
  std::size_t i = 0;
  const std::uint64_t before = g_allocations.load(std::memory_order_relaxed);
  for (auto _ : state) {
    wheels = ControlStep(kin, odometry, wheels, commands[i++ % kCommands]);
    benchmark::DoNotOptimize(wheels.data());
  }
  const std::uint64_t allocations = g_allocations.load(std::memory_order_relaxed) - before;
  state.counters["allocs_per_step"] = benchmark::Counter(static_cast<double>(allocations), benchmark::Counter::kAvgIterations);
  if (allocations != 0) state.SkipWithError("the control step allocated: it must not (real-time path)");
}
BENCHMARK(BM_ControlStepAllocations);

// ---- the pieces ------------------------------------------------------------

void BM_Inverse(benchmark::State& state) {
  const ChassisKinematics& kin = PaperKinematics();
  const auto& commands = Commands();
  std::size_t i = 0;
  for (auto _ : state) {
    WheelVector u = kin.Inverse(commands[i++ % kCommands]);
    benchmark::DoNotOptimize(u.data());
  }
}
BENCHMARK(BM_Inverse);

void BM_SaturateTwist(benchmark::State& state) {
  const ChassisKinematics& kin = PaperKinematics();
  const auto& commands = Commands();
  std::size_t i = 0;
  for (auto _ : state) {
    SaturatedTwist s = SaturateTwist(kin, commands[i++ % kCommands]);
    benchmark::DoNotOptimize(s);
  }
}
BENCHMARK(BM_SaturateTwist);

void BM_Forward(benchmark::State& state) {
  const ChassisKinematics& kin = PaperKinematics();
  const auto& commands = Commands();
  std::array<WheelVector, kCommands> measured;
  for (std::size_t k = 0; k < kCommands; ++k) measured[k] = kin.Inverse(commands[k]);
  std::size_t i = 0;
  for (auto _ : state) {
    ForwardResult r = kin.Forward(measured[i++ % kCommands]);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_Forward);

void BM_OdometryUpdate(benchmark::State& state) {
  const auto& commands = Commands();
  Odometry odometry;
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(odometry.Update(commands[i++ % kCommands], kDt_s));
  }
}
BENCHMARK(BM_OdometryUpdate);

// Not on the real-time path (they allocate their result lists): for scale.
void BM_MaxTwistAlong(benchmark::State& state) {
  const ChassisKinematics& kin = PaperKinematics();
  const auto& commands = Commands();
  std::size_t i = 0;
  const std::uint64_t before = g_allocations.load(std::memory_order_relaxed);
  for (auto _ : state) {
    MaxTwistResult r = MaxTwistAlong(kin, commands[i++ % kCommands]);
    benchmark::DoNotOptimize(r);
  }
  state.counters["allocs_per_call"] = benchmark::Counter(
      static_cast<double>(g_allocations.load(std::memory_order_relaxed) - before), benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_MaxTwistAlong);

void BM_FeasibleRegion(benchmark::State& state) {
  const ChassisKinematics& kin = PaperKinematics();
  for (auto _ : state) {
    std::vector<PlanarVelocity> poly = FeasibleRegion(kin, 1.0);
    benchmark::DoNotOptimize(poly.data());
  }
}
BENCHMARK(BM_FeasibleRegion);

}  // namespace

BENCHMARK_MAIN();
