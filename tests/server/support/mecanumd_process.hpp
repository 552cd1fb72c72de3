#pragma once
// Black-box test support: runs the real mecanumd binary on free ports
// (--port 0 --ws-port 0), reads the bound ports from its start-up line, and
// talks to it over real HTTP (cpp-httplib's client).

#include <httplib.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace mecanumd::server_test {

/// The repository root (for config/ presets and docs).
std::string SourceDir();
/// The mecanumd binary under test.
std::string BinaryPath();

/// The default preset (config/paper_mecanum.json) as JSON, for tests to modify.
nlohmann::json DefaultConfig();
/// Writes `config` to a fresh temporary file and returns its path.
std::string WriteTempConfig(const nlohmann::json& config);
/// A fresh temporary directory.
std::string MakeTempDir();

struct ProcessOptions {
  std::optional<nlohmann::json> config{};  ///< written to a temp file; nullopt: the default preset
  std::vector<std::string> extra_args{};   ///< after --config and the port flags
  std::map<std::string, std::string> env{};
  bool free_ports{true};                 ///< pass --port 0 --ws-port 0
  std::vector<int> inherit_fds{};        ///< descriptors mecanumd inherits (e.g. --can-fd N)

  ProcessOptions& WithConfig(nlohmann::json c) { config = std::move(c); return *this; }
  ProcessOptions& WithArgs(std::vector<std::string> a) { extra_args = std::move(a); return *this; }
  ProcessOptions& WithEnv(const std::string& k, const std::string& v) { env[k] = v; return *this; }
};

/// One running mecanumd. The destructor sends SIGTERM and waits for it.
class MecanumdProcess {
 public:
  explicit MecanumdProcess(ProcessOptions options = {});
  ~MecanumdProcess();
  MecanumdProcess(const MecanumdProcess&) = delete;
  MecanumdProcess& operator=(const MecanumdProcess&) = delete;

  [[nodiscard]] int pid() const { return pid_; }
  [[nodiscard]] int port() const { return port_; }
  [[nodiscard]] int ws_port() const { return ws_port_; }
  [[nodiscard]] std::string url() const { return "http://127.0.0.1:" + std::to_string(port_); }
  /// A client with short timeouts.
  [[nodiscard]] httplib::Client Client() const;
  /// Everything the process wrote so far (stdout and stderr).
  [[nodiscard]] std::string Output() const;
  /// Sends SIGTERM and returns the exit status (-1 if it had to be killed).
  int Terminate(std::chrono::milliseconds timeout = std::chrono::milliseconds(5000));
  /// Sends `signal_number` and returns the exit status (-1 if it had to be killed).
  int Signal(int signal_number, std::chrono::milliseconds timeout = std::chrono::milliseconds(5000));

 private:
  int pid_{-1};
  int port_{0};
  int ws_port_{0};
  std::string log_path_;
};

/// VmRSS of `pid` in KiB, from /proc (nullopt if unreadable).
[[nodiscard]] std::optional<long> VmRssKiB(int pid);

/// Result of running a process to completion.
struct RunResult {
  int exit_code{-1};
  std::string output;  ///< stdout and stderr
};
/// Runs mecanumd with `args` (and `env` added) and waits up to `timeout` for it to exit.
RunResult RunToExit(const std::vector<std::string>& args, const std::map<std::string, std::string>& env = {},
                    std::chrono::milliseconds timeout = std::chrono::milliseconds(5000), const std::vector<int>& inherit_fds = {});

/// A reply parsed as JSON (null if the body is not JSON).
struct JsonReply {
  int status{0};
  nlohmann::json body;
  std::string raw;
  httplib::Headers headers;
};

JsonReply Get(httplib::Client& client, const std::string& path, const httplib::Headers& headers = {});
JsonReply Send(httplib::Client& client, const std::string& method, const std::string& path, const std::string& body,
               const std::string& content_type = "application/json", const httplib::Headers& headers = {});
JsonReply SendJson(httplib::Client& client, const std::string& method, const std::string& path, const nlohmann::json& body,
                   const httplib::Headers& headers = {});

/// A TCP connection to 127.0.0.1:`port` (the caller closes it), or -1.
int ConnectLoopback(int port);

/// Opens a TCP connection, writes `bytes`, reads whatever comes back within
/// `wait`, and closes. For input no HTTP client would send.
std::string RawExchange(int port, const std::string& bytes, std::chrono::milliseconds wait);

/// What a refused request must not change: GET /api/v1/state without its
/// clocks and counters (mode, reason, e-stop, command, pose, twist,
/// saturation, rejected commands) and the whole GET /api/v1/config.
nlohmann::json ObservableState(httplib::Client& client);

/// Polls GET /api/v1/state until `predicate` holds or `timeout` passes; returns the last state.
nlohmann::json WaitForState(httplib::Client& client, const std::function<bool(const nlohmann::json&)>& predicate,
                            std::chrono::milliseconds timeout);

}  // namespace mecanumd::server_test
