// Start-up and shutdown of the binary: flags, config errors as one clear
// line, the remote-bind rule, the parseable listening line, signals.

#include "tests/server/support/mecanumd_process.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <signal.h>
#include <thread>

namespace mecanumd::server_test {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

std::size_t Lines(const std::string& s) { return static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n')); }

TEST(Startup, InvalidConfigExitsNonZeroWithOneLineNamingFileAndPath) {
  json config = DefaultConfig();
  config["wheels"][2]["gamma_deg"] = 91;
  const std::string path = WriteTempConfig(config);
  const RunResult r = RunToExit({"--config", path, "--port", "0", "--ws-port", "0"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(Lines(r.output), 1u) << r.output;
  EXPECT_NE(r.output.find(path + ": /wheels/2/gamma_deg: must be between -89 and 89 (got 91)"), std::string::npos) << r.output;
}

TEST(Startup, MissingConfigFileExitsNonZero) {
  const RunResult r = RunToExit({"--config", "/nonexistent/robot.json"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(Lines(r.output), 1u) << r.output;
  EXPECT_NE(r.output.find("/nonexistent/robot.json"), std::string::npos);
}

TEST(Startup, BadFlagsExitNonZeroWithOneLine) {
  for (const std::vector<std::string>& args :
       std::vector<std::vector<std::string>>{{"--port", "http"}, {"--port", "70000"}, {"--warp-drive"}, {"--log-level", "chatty"},
                                             {"--bind", "not an address"}, {"--port"}, {"--port", "9000", "--ws-port", "9000"},
                                             {"--vda-serial", "a/b"}, {"--mqtt-broker", "tcp://x"}, {"--fleet=yes"}}) {
    const RunResult r = RunToExit(args);
    EXPECT_NE(r.exit_code, 0) << args[0];
    EXPECT_EQ(Lines(r.output), 1u) << r.output;
    EXPECT_EQ(r.output.rfind("mecanumd: ", 0), 0u) << r.output;
  }
}

TEST(Startup, RemoteBindWithoutTokenIsRefused) {
  const RunResult r = RunToExit({"--bind", "0.0.0.0", "--port", "0", "--ws-port", "0"});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_EQ(Lines(r.output), 1u) << r.output;
  EXPECT_NE(r.output.find("refusing to listen on 0.0.0.0 without an API token"), std::string::npos) << r.output;
  // It says how to pass the token, in a container too (where 0.0.0.0 is the default).
  EXPECT_NE(r.output.find("Set MECANUMD_TOKEN"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("in a container: run -e MECANUMD_TOKEN=..."), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("MECANUMD_TOKEN_FILE"), std::string::npos) << r.output;
}

TEST(Startup, RemoteBindWithTokenOrExplicitOptOutStarts) {
  {
    MecanumdProcess server(ProcessOptions().WithArgs({"--bind", "0.0.0.0"}).WithEnv("MECANUMD_TOKEN", "t"));
    httplib::Client client = server.Client();
    EXPECT_EQ(Get(client, "/healthz").status, 200);
  }
  MecanumdProcess server(ProcessOptions().WithArgs({"--bind", "0.0.0.0", "--allow-remote-without-token"}));
  httplib::Client client = server.Client();
  EXPECT_EQ(Get(client, "/healthz").status, 200);
}

TEST(Startup, ListeningLineGivesBothBoundPorts) {
  MecanumdProcess server;
  EXPECT_GT(server.port(), 0);
  EXPECT_GT(server.ws_port(), 0);
  EXPECT_NE(server.port(), server.ws_port());
  EXPECT_NE(server.Output().find("listening http=127.0.0.1:" + std::to_string(server.port()) + " ws=127.0.0.1:" +
                                 std::to_string(server.ws_port())),
            std::string::npos);
}

TEST(Startup, FlagsOverrideTheConfigFile) {
  json config = DefaultConfig();
  config["server"] = {{"log_level", "warn"}, {"port", 1}, {"ws_port", 2}};
  MecanumdProcess server(ProcessOptions().WithConfig(config).WithArgs({"--log-level", "debug"}));
  httplib::Client client = server.Client();
  ASSERT_EQ(Get(client, "/api/v1/state").status, 200);
  // --port 0 beat port 1; --log-level debug beat warn, so the access log shows the request.
  std::this_thread::sleep_for(50ms);
  EXPECT_NE(server.Output().find("http GET /api/v1/state 200"), std::string::npos) << server.Output();
}

TEST(Startup, PortInUseExitsNonZero) {
  MecanumdProcess first;
  const RunResult r = RunToExit({"--port", std::to_string(first.port()), "--ws-port", "0"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("cannot listen for HTTP on 127.0.0.1:" + std::to_string(first.port())), std::string::npos) << r.output;
}

TEST(Startup, SigtermAndSigintExitZero) {
  for (int sig : {SIGTERM, SIGINT}) {
    MecanumdProcess server;
    httplib::Client client = server.Client();
    ASSERT_EQ(SendJson(client, "POST", "/api/v1/cmd/twist", {{"vx", 0.2}}).status, 200);
    EXPECT_EQ(server.Signal(sig), 0) << server.Output();
    EXPECT_NE(server.Output().find("stopped"), std::string::npos);
  }
}

TEST(Startup, HelpPrintsUsageAndExitsZero) {
  const RunResult r = RunToExit({"--help"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("--allow-remote-without-token"), std::string::npos);
  EXPECT_NE(r.output.find("MECANUMD_TOKEN"), std::string::npos);
}

}  // namespace
}  // namespace mecanumd::server_test
