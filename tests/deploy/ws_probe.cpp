// ws_probe: the WebSocket check of the container test. Connects to mecanumd's
// WebSocket, subscribes, and checks that telemetry arrives.
//
//   ws_probe PORT [TOKEN]
//
// Exit 0 and one line "telemetry: N messages, seq A..B, mode M" when, after
// the hello and the subscribe's ack, three telemetry messages arrive with
// increasing seq and the state's fields; exit 1 with the reason otherwise.

#include "tests/server/ws/ws_test_client.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace {

int Fail(const std::string& why) {
  std::fprintf(stderr, "ws_probe: %s\n", why.c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3) return Fail("usage: ws_probe PORT [TOKEN]");
  using mecanumd::test::WsClientOptions;
  using mecanumd::test::WsTestClient;
  using namespace std::chrono_literals;

  WsClientOptions options;
  if (argc == 3) options.bearer = argv[2];
  WsTestClient client;
  const int port = std::atoi(argv[1]);
  const int status = client.Connect(port, options);
  if (status != 101) return Fail("upgrade answered " + std::to_string(status) + ": " + client.refusal_body());
  if (!client.NextOfType("hello", 5s)) return Fail("no hello message");
  client.SendJson({{"type", "subscribe"}, {"rate_hz", 20}, {"id", 1}});
  const auto ack = client.NextOfType("ack", 5s);
  if (!ack || ack->value("id", 0) != 1) return Fail("no ack for the subscribe");

  constexpr int kWanted = 3;
  long long first_seq = -1;
  long long last_seq = -1;
  std::string mode;
  for (int i = 0; i < kWanted; ++i) {
    // Generous: the container may share two busy cores with a build.
    const auto t = client.NextOfType("telemetry", 10s);
    if (!t) return Fail("telemetry message " + std::to_string(i + 1) + " of " + std::to_string(kWanted) + " did not arrive");
    if (!t->contains("seq") || !t->contains("wheels") || !t->contains("pose") || !t->contains("mode")) {
      return Fail("telemetry lacks the state's fields: " + t->dump());
    }
    const long long seq = (*t)["seq"].get<long long>();
    if (seq <= last_seq) return Fail("telemetry seq did not increase: " + std::to_string(last_seq) + " then " + std::to_string(seq));
    if (first_seq < 0) first_seq = seq;
    last_seq = seq;
    mode = (*t)["mode"].get<std::string>();
  }
  client.Close();
  std::printf("telemetry: %d messages, seq %lld..%lld, mode %s\n", kWanted, first_seq, last_seq, mode.c_str());
  return 0;
}
