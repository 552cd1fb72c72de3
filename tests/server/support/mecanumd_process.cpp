#include "tests/server/support/mecanumd_process.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace mecanumd::server_test {

using nlohmann::json;
using namespace std::chrono_literals;

namespace {

constexpr auto kStartTimeout = 10s;

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// fork + exec with stdout and stderr to `log_path`.
int Spawn(const std::vector<std::string>& args, const std::map<std::string, std::string>& env, const std::string& log_path,
          const std::vector<int>& inherit_fds = {}) {
  std::vector<std::string> argv_storage{BinaryPath()};
  argv_storage.insert(argv_storage.end(), args.begin(), args.end());
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    const int fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
      close(fd);
    }
    if (chdir(SourceDir().c_str()) != 0) _exit(127);
    // The parent's descriptors are close-on-exec; these stay open in mecanumd.
    for (const int inherited : inherit_fds) {
      if (fcntl(inherited, F_SETFD, 0) != 0) _exit(127);
    }
    for (const auto& [k, v] : env) setenv(k.c_str(), v.c_str(), 1);
    std::vector<char*> argv;
    for (auto& a : argv_storage) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

// Waits for `pid` up to `timeout`; returns the exit code, or -1 after SIGKILL.
int WaitExit(int pid, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  int status = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    std::this_thread::sleep_for(10ms);
  }
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return -1;
}

// A sanitizer's report in the server's output (the asan and tsan presets build
// mecanumd instrumented) fails the test that ran it, whatever else it asserted.
void CheckNoSanitizerReport(const std::string& output) {
  for (const char* marker : {"ERROR: AddressSanitizer", "ERROR: LeakSanitizer", "WARNING: ThreadSanitizer", "runtime error: "}) {
    const auto at = output.find(marker);
    if (at != std::string::npos) ADD_FAILURE() << "mecanumd reported:\n" << output.substr(at > 200 ? at - 200 : 0, 6000);
  }
}

// ---- The exchange log of the contract check (tests/contract/validate_responses.mjs) ----
// With MECANUMD_CONTRACT_LOG set, every request a test client sends and the
// reply it gets are appended to that file as one JSON line, so the Node
// validator can check each reply against server/openapi.json.

std::string Base64(std::string_view bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) | (static_cast<unsigned char>(bytes[i + 1]) << 8) | static_cast<unsigned char>(bytes[i + 2]);
    out += {kAlphabet[(v >> 18) & 63], kAlphabet[(v >> 12) & 63], kAlphabet[(v >> 6) & 63], kAlphabet[v & 63]};
  }
  if (i + 1 == bytes.size()) {
    const unsigned v = static_cast<unsigned char>(bytes[i]) << 16;
    out += {kAlphabet[(v >> 18) & 63], kAlphabet[(v >> 12) & 63], '=', '='};
  } else if (i + 2 == bytes.size()) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) | (static_cast<unsigned char>(bytes[i + 1]) << 8);
    out += {kAlphabet[(v >> 18) & 63], kAlphabet[(v >> 12) & 63], kAlphabet[(v >> 6) & 63], '='};
  }
  return out;
}

// A body as JSON text if it is valid UTF-8, else base64 (bodies with invalid UTF-8 are part of the catalogue).
void PutBody(json& entry, const std::string& key, const std::string& body) {
  try {
    (void)json(body).dump();  // throws on invalid UTF-8
    entry[key] = body;
  } catch (const json::exception&) {
    entry[key + "_base64"] = Base64(body);
  }
}

struct Exchange {
  std::string method;
  std::string path;  // with the query string
  std::string request_content_type;  // "" when none was sent
  std::string request_body;
  int status{0};
  httplib::Headers response_headers;
  std::string response_body;
  std::string via;  // "client" or "raw"
};

void LogExchange(const Exchange& x) {
  static const char* const log_path = std::getenv("MECANUMD_CONTRACT_LOG");
  if (log_path == nullptr || *log_path == '\0') return;
  json entry;
  if (const auto* test = ::testing::UnitTest::GetInstance()->current_test_info()) {
    entry["test"] = std::string(test->test_suite_name()) + "." + test->name();
  }
  entry["via"] = x.via;
  entry["method"] = x.method;
  entry["path"] = x.path;
  entry["request_content_type"] = x.request_content_type.empty() ? json(nullptr) : json(x.request_content_type);
  PutBody(entry, "request_body", x.request_body);
  entry["status"] = x.status;
  json headers = json::object();
  for (const auto& [k, v] : x.response_headers) {
    std::string key = k;
    std::transform(key.begin(), key.end(), key.begin(), [](unsigned char c) { return std::tolower(c); });
    headers[key] = v;
  }
  entry["response_headers"] = headers;
  PutBody(entry, "response_body", x.response_body);
  // One write with O_APPEND per line: tests running in parallel do not interleave.
  const std::string line = entry.dump(-1, ' ', false, json::error_handler_t::replace) + "\n";
  const int fd = open(log_path, O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) return;
  (void)!write(fd, line.data(), line.size());
  close(fd);
}

// The first HTTP response in `reply`, if it arrived whole.
std::optional<Exchange> ParseRawExchange(const std::string& request, const std::string& reply) {
  static const std::regex kRequestLine(R"(^([A-Z]+) (/[^ \r\n]*) HTTP/1\.[01]\r\n)");
  static const std::regex kStatusLine(R"(^HTTP/1\.[01] (\d{3})[^\r\n]*\r\n)");
  std::smatch req_m;
  std::smatch res_m;
  if (!std::regex_search(request, req_m, kRequestLine) || !std::regex_search(reply, res_m, kStatusLine)) return std::nullopt;
  const auto req_head_end = request.find("\r\n\r\n");
  const auto res_head_end = reply.find("\r\n\r\n");
  if (req_head_end == std::string::npos || res_head_end == std::string::npos) return std::nullopt;
  Exchange x;
  x.via = "raw";
  x.method = req_m[1];
  x.path = req_m[2];
  x.status = std::stoi(res_m[1]);
  const auto headers_of = [](const std::string& text, std::size_t from, std::size_t to) {
    httplib::Headers out;
    std::istringstream lines(text.substr(from, to - from));
    std::string line;
    while (std::getline(lines, line)) {
      if (!line.empty() && line.back() == '\r') line.pop_back();
      const auto colon = line.find(':');
      if (colon == std::string::npos) continue;
      std::string key = line.substr(0, colon);
      std::transform(key.begin(), key.end(), key.begin(), [](unsigned char c) { return std::tolower(c); });
      const auto value = line.find_first_not_of(' ', colon + 1);
      out.emplace(key, value == std::string::npos ? std::string() : line.substr(value));
    }
    return out;
  };
  const httplib::Headers req_headers = headers_of(request, request.find("\r\n") + 2, req_head_end);
  if (auto it = req_headers.find("content-type"); it != req_headers.end()) x.request_content_type = it->second;
  x.request_body = request.substr(req_head_end + 4);
  x.response_headers = headers_of(reply, reply.find("\r\n") + 2, res_head_end);
  const auto length = x.response_headers.find("content-length");
  if (length == x.response_headers.end()) return std::nullopt;
  const std::size_t body_bytes = std::stoul(length->second);
  if (reply.size() < res_head_end + 4 + body_bytes) return std::nullopt;
  x.response_body = reply.substr(res_head_end + 4, body_bytes);
  return x;
}

}  // namespace

std::string SourceDir() { return MECANUMD_SOURCE_DIR; }
std::string BinaryPath() { return MECANUMD_BINARY; }

std::optional<long> VmRssKiB(int pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string key;
  while (in >> key) {
    if (key == "VmRSS:") {
      long kib = 0;
      in >> kib;
      return kib;
    }
    std::string rest;
    std::getline(in, rest);
  }
  return std::nullopt;
}

json DefaultConfig() {
  std::ifstream in(SourceDir() + "/config/paper_mecanum.json");
  return json::parse(in);
}

// Every temporary directory of this test process, removed when it exits.
struct TempDirs {
  std::mutex mutex;
  std::vector<std::string> paths;
  ~TempDirs() {
    std::error_code ec;
    for (const auto& p : paths) std::filesystem::remove_all(p, ec);
  }
};
TempDirs& AllTempDirs() {
  static TempDirs dirs;
  return dirs;
}

std::string MakeTempDir() {
  std::string templ = "/tmp/mecanumd_test_XXXXXX";
  if (!mkdtemp(templ.data())) throw std::runtime_error("mkdtemp failed");
  std::lock_guard lock(AllTempDirs().mutex);
  AllTempDirs().paths.push_back(templ);
  return templ;
}

std::string WriteTempConfig(const json& config) {
  const std::string path = MakeTempDir() + "/config.json";
  std::ofstream(path) << config.dump(2);
  return path;
}

MecanumdProcess::MecanumdProcess(ProcessOptions options) {
  log_path_ = MakeTempDir() + "/mecanumd.log";
  std::vector<std::string> args;
  if (options.config) {
    args = {"--config", WriteTempConfig(*options.config)};
  } else {
    args = {"--config", SourceDir() + "/config/paper_mecanum.json"};
  }
  if (options.free_ports) args.insert(args.end(), {"--port", "0", "--ws-port", "0"});
  args.insert(args.end(), options.extra_args.begin(), options.extra_args.end());
  pid_ = Spawn(args, options.env, log_path_, options.inherit_fds);

  static const std::regex kListening(R"(listening http=\S+:(\d+) ws=\S+:(\d+))");
  const auto deadline = std::chrono::steady_clock::now() + kStartTimeout;
  while (std::chrono::steady_clock::now() < deadline) {
    std::smatch m;
    const std::string out = Output();
    if (std::regex_search(out, m, kListening)) {
      port_ = std::stoi(m[1]);
      ws_port_ = std::stoi(m[2]);
      return;
    }
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      throw std::runtime_error("mecanumd exited during start-up:\n" + Output());
    }
    std::this_thread::sleep_for(20ms);
  }
  Terminate();
  throw std::runtime_error("mecanumd printed no start-up line within 10 s:\n" + Output());
}

MecanumdProcess::~MecanumdProcess() {
  if (pid_ > 0) Terminate();
}

int MecanumdProcess::Terminate(std::chrono::milliseconds timeout) { return Signal(SIGTERM, timeout); }

int MecanumdProcess::Signal(int signal_number, std::chrono::milliseconds timeout) {
  if (pid_ <= 0) return -1;
  kill(pid_, signal_number);
  const int code = WaitExit(pid_, timeout);
  pid_ = -1;
  CheckNoSanitizerReport(Output());
  return code;
}

httplib::Client MecanumdProcess::Client() const {
  httplib::Client client("127.0.0.1", port_);
  client.set_connection_timeout(2s);
  client.set_read_timeout(5s);
  client.set_write_timeout(5s);
  client.set_logger([](const httplib::Request& req, const httplib::Response& res) {
    Exchange x;
    x.via = "client";
    x.method = req.method;
    x.path = req.path;
    x.request_content_type = req.get_header_value("Content-Type");
    x.request_body = req.body;
    x.status = res.status;
    x.response_headers = res.headers;
    x.response_body = res.body;
    LogExchange(x);
  });
  return client;
}

std::string MecanumdProcess::Output() const { return ReadFile(log_path_); }

RunResult RunToExit(const std::vector<std::string>& args, const std::map<std::string, std::string>& env,
                    std::chrono::milliseconds timeout, const std::vector<int>& inherit_fds) {
  const std::string log = MakeTempDir() + "/run.log";
  const int pid = Spawn(args, env, log, inherit_fds);
  RunResult r;
  r.exit_code = WaitExit(pid, timeout);
  r.output = ReadFile(log);
  CheckNoSanitizerReport(r.output);
  return r;
}

namespace {
JsonReply ToReply(const httplib::Result& result) {
  JsonReply r;
  if (!result) {
    r.status = -1;
    r.raw = "no reply: " + httplib::to_string(result.error());
    return r;
  }
  r.status = result->status;
  r.raw = result->body;
  r.headers = result->headers;
  r.body = json::parse(result->body, nullptr, /*allow_exceptions=*/false);
  if (r.body.is_discarded()) r.body = nullptr;
  return r;
}
}  // namespace

JsonReply Get(httplib::Client& client, const std::string& path, const httplib::Headers& headers) {
  return ToReply(client.Get(path, headers));
}

JsonReply Send(httplib::Client& client, const std::string& method, const std::string& path, const std::string& body,
               const std::string& content_type, const httplib::Headers& headers) {
  httplib::Request req;
  req.method = method;
  req.path = path;
  req.headers = headers;
  req.body = body;
  if (!content_type.empty()) req.set_header("Content-Type", content_type);
  return ToReply(client.send(req));
}

JsonReply SendJson(httplib::Client& client, const std::string& method, const std::string& path, const json& body,
                   const httplib::Headers& headers) {
  return Send(client, method, path, body.is_null() ? std::string() : body.dump(), body.is_null() ? "" : "application/json", headers);
}

int ConnectLoopback(int port) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return -1;
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0) {
    close(fd);
    return -1;
  }
  return fd;
}

std::string RawExchange(int port, const std::string& bytes, std::chrono::milliseconds wait) {
  const int fd = ConnectLoopback(port);
  if (fd < 0) return {};
  std::string reply;
  {
    (void)send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL);
    const auto deadline = std::chrono::steady_clock::now() + wait;
    char buf[4096];
    while (std::chrono::steady_clock::now() < deadline) {
      pollfd p{fd, POLLIN, 0};
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (poll(&p, 1, static_cast<int>(std::max<long long>(1, left.count()))) <= 0) break;
      const ssize_t n = recv(fd, buf, sizeof(buf), 0);
      if (n <= 0) break;
      reply.append(buf, static_cast<std::size_t>(n));
    }
  }
  close(fd);
  if (auto exchange = ParseRawExchange(bytes, reply)) LogExchange(*exchange);
  return reply;
}

json ObservableState(httplib::Client& client) {
  json s = Get(client, "/api/v1/state").body;
  return {{"mode", s["mode"]},       {"reason", s["reason"]}, {"estop", s["estop"]},         {"command", s["command"]},
          {"pose", s["pose"]},       {"twist", s["twist"]},   {"saturation", s["saturation"]},
          {"rejected", s.value("rejected_commands", json(nullptr))},
          {"config", Get(client, "/api/v1/config").body}};
}

json WaitForState(httplib::Client& client, const std::function<bool(const json&)>& predicate, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  json state;
  while (true) {
    state = Get(client, "/api/v1/state").body;
    if (predicate(state) || std::chrono::steady_clock::now() >= deadline) return state;
    std::this_thread::sleep_for(10ms);
  }
}

}  // namespace mecanumd::server_test
