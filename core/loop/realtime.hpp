#pragma once
// Real-time setup of the loop thread: SCHED_FIFO, mlockall, CPU affinity and
// a pre-faulted stack. The loop thread calls ApplyRealtimeSettings() on
// itself before its first cycle (it only records error numbers, no strings);
// the starting thread turns the outcome into the one warning.

#include "core/config/robot_config.hpp"

#include <cstddef>
#include <string>

namespace mecanumd {

/// What the setup got; errno values are 0 on success (or when not asked).
struct RealtimeOutcome {
  bool requested{false};
  bool sched_fifo{false};
  int sched_errno{0};
  bool memory_locked{false};
  int mlock_errno{0};
  std::size_t locked_bytes{0};  ///< VmLck right after the lock (what the process holds locked)
  bool cpu_requested{false};
  bool cpu_pinned{false};
  int affinity_errno{0};
};

inline constexpr std::size_t kPrefaultStackBytes = 256 * 1024;

/// Calling thread (the loop thread, before its first cycle): pre-faults
/// kPrefaultStackBytes of stack, then mlockall(MCL_CURRENT), SCHED_FIFO at
/// settings.priority, optional affinity to settings.cpu.
///
/// MCL_CURRENT and not MCL_FUTURE: the loop allocates everything it uses
/// before this point (the control loop, its queues, telemetry buffers, the
/// drive) and never after, so locking what is mapped now covers the loop; the
/// HTTP and WebSocket buffers allocated later stay pageable and bounded by
/// their own limits instead of being locked without bound.
/// Does nothing but the stack pre-fault when settings.enabled is false.
/// Never throws; no allocation.
[[nodiscard]] RealtimeOutcome ApplyRealtimeSettings(const RealtimeSettings& settings);

/// VmLck of this process in bytes (0 if unknown). Not RT.
[[nodiscard]] std::size_t LockedMemoryBytes();

/// Touches `bytes` of the calling thread's stack so the loop never page-faults on it.
void PrefaultStack(std::size_t bytes);

/// Asks the kernel's PM QoS for a zero CPU wake-up (DMA) latency, as
/// cyclictest does by default: writes 0 to /dev/cpu_dma_latency and returns
/// the file descriptor, which must stay open for the request to hold; -1 if
/// the device is missing or not writable (not an error: deep idle states
/// then only add wake-up latency). Not RT; call off the loop.
[[nodiscard]] int RequestZeroCpuDmaLatency();
/// Ends the request (closes the descriptor; -1 is ignored).
void ReleaseCpuDmaLatency(int fd);

/// The single warning for what failed and how to grant it; empty when
/// everything that was asked for was obtained. Not RT.
[[nodiscard]] std::string RealtimeWarning(const RealtimeSettings& settings, const RealtimeOutcome& outcome);

}  // namespace mecanumd
