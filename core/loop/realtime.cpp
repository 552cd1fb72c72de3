#include "core/loop/realtime.hpp"

#include <fcntl.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <thread>

namespace mecanumd {

void PrefaultStack(std::size_t bytes) {
  // A volatile buffer the compiler cannot drop; one write per page is enough.
  constexpr std::size_t kPage = 4096;
  constexpr std::size_t kChunk = 16 * 1024;
  volatile unsigned char chunk[kChunk];
  for (std::size_t i = 0; i < kChunk; i += kPage / 4) chunk[i] = 0;
  if (bytes > kChunk) PrefaultStack(bytes - kChunk);  // recursion walks down the stack
  chunk[0] = chunk[0];
}

RealtimeOutcome ApplyRealtimeSettings(const RealtimeSettings& settings) {
  RealtimeOutcome out;
  out.requested = settings.enabled;
  PrefaultStack(kPrefaultStackBytes);  // before the lock, so these pages are among the locked ones
  if (settings.enabled) {
    if (mlockall(MCL_CURRENT) == 0) {
      out.memory_locked = true;
      out.locked_bytes = LockedMemoryBytes();
    } else {
      out.mlock_errno = errno;
    }
    sched_param param{};
    param.sched_priority = settings.priority;
    const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
    if (rc == 0) {
      out.sched_fifo = true;
    } else {
      out.sched_errno = rc;
    }
    if (settings.cpu) {
      out.cpu_requested = true;
      cpu_set_t set;
      CPU_ZERO(&set);
      if (*settings.cpu >= 0 && *settings.cpu < CPU_SETSIZE) {
        CPU_SET(static_cast<std::size_t>(*settings.cpu), &set);
        const int arc = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
        if (arc == 0) {
          out.cpu_pinned = true;
        } else {
          out.affinity_errno = arc;
        }
      } else {
        out.affinity_errno = EINVAL;
      }
    }
  }
  return out;
}

std::size_t LockedMemoryBytes() {
  // /proc/self/status has "VmLck:    1234 kB"; read with plain syscalls (no iostream, no allocation).
  const int fd = open("/proc/self/status", O_RDONLY | O_CLOEXEC);
  if (fd < 0) return 0;
  char buf[4096];
  const ssize_t n = read(fd, buf, sizeof buf - 1);
  close(fd);
  if (n <= 0) return 0;
  buf[n] = '\0';
  const char* line = std::strstr(buf, "VmLck:");
  if (line == nullptr) return 0;
  return static_cast<std::size_t>(std::strtoull(line + 6, nullptr, 10)) * 1024;
}

int RequestZeroCpuDmaLatency() {
  const int fd = open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC);
  if (fd < 0) return -1;
  const std::int32_t zero_us = 0;
  if (write(fd, &zero_us, sizeof zero_us) != static_cast<ssize_t>(sizeof zero_us)) {
    close(fd);
    return -1;
  }
  return fd;
}

void ReleaseCpuDmaLatency(int fd) {
  if (fd >= 0) close(fd);
}

std::string RealtimeWarning(const RealtimeSettings& settings, const RealtimeOutcome& outcome) {
  if (!outcome.requested) return {};
  std::string failed;
  auto add = [&failed](const std::string& what) {
    if (!failed.empty()) failed += "; ";
    failed += what;
  };
  if (!outcome.sched_fifo) {
    add("SCHED_FIFO priority " + std::to_string(settings.priority) + " refused (" +
        std::strerror(outcome.sched_errno) + ")");
  }
  if (!outcome.memory_locked) add(std::string("mlockall refused (") + std::strerror(outcome.mlock_errno) + ")");
  if (outcome.cpu_requested && !outcome.cpu_pinned) {
    add("pinning to CPU " + std::to_string(settings.cpu.value_or(-1)) + " failed (" +
        std::strerror(outcome.affinity_errno) + "; this machine has " +
        std::to_string(std::thread::hardware_concurrency()) + " CPUs)");
  }
  if (failed.empty()) return {};
  std::string warning = "real-time setup incomplete: " + failed + ".";
  if (!outcome.sched_fifo) warning += " The control loop runs at normal priority.";
  if (!outcome.sched_fifo || !outcome.memory_locked) {
    warning +=
        " To grant it: run as root, or give the binary CAP_SYS_NICE and CAP_IPC_LOCK "
        "(setcap cap_sys_nice,cap_ipc_lock+ep mecanumd), or set 'rtprio 99' and 'memlock unlimited' for the user "
        "in /etc/security/limits.conf; in a container add";
    // Name only the container flags for what was refused (docs/deploy.md).
    if (!outcome.sched_fifo) {
      warning += " --cap-add SYS_NICE (and on a cgroup v1 host a real-time budget: --cpu-rt-runtime)";
    }
    if (!outcome.memory_locked) warning += " --cap-add IPC_LOCK";
    warning += ".";
  }
  return warning;
}

}  // namespace mecanumd
