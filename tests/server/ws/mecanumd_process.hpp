#pragma once
// Runs the real `mecanumd` binary for end-to-end tests and the benchmark:
// starts it with --port 0 --ws-port 0, reads the start-up line
// "listening http=HOST:PORT ws=HOST:WSPORT" for the bound ports, and stops it
// with SIGTERM. Also reads the process's memory and CPU time from /proc.

#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include <sys/types.h>

namespace mecanumd::test {

class MecanumdProcess {
 public:
  MecanumdProcess() = default;
  ~MecanumdProcess();
  MecanumdProcess(const MecanumdProcess&) = delete;
  MecanumdProcess& operator=(const MecanumdProcess&) = delete;

  /// Starts `binary` with `args` (plus --port 0 --ws-port 0 unless given);
  /// true once the start-up line arrived within `timeout`.
  bool Start(const std::string& binary, std::vector<std::string> args,
             std::chrono::milliseconds timeout = std::chrono::milliseconds(10000));
  /// SIGTERM, then SIGKILL after `timeout`; returns the exit status (-1 if killed).
  int Stop(std::chrono::milliseconds timeout = std::chrono::milliseconds(5000));

  [[nodiscard]] pid_t pid() const { return pid_; }
  [[nodiscard]] int http_port() const { return http_port_; }
  [[nodiscard]] int ws_port() const { return ws_port_; }
  /// Everything the process printed so far.
  [[nodiscard]] std::string output() const;

 private:
  void Drain(std::chrono::milliseconds timeout);
  pid_t pid_{-1};
  int out_fd_{-1};
  std::string output_;
  int http_port_{0};
  int ws_port_{0};
};

/// VmRSS of `pid` in KiB (nullopt if unreadable).
[[nodiscard]] std::optional<long> VmRssKiB(pid_t pid);
/// utime + stime of `pid` in seconds.
[[nodiscard]] std::optional<double> CpuSeconds(pid_t pid);

/// Writes `text` to a new temporary file and returns its path.
[[nodiscard]] std::string WriteTempFile(const std::string& text, const std::string& suffix = ".json");

}  // namespace mecanumd::test
