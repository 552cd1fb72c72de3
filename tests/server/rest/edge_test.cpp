// The HTTP edge against the real binary: slow clients cannot delay an e-stop,
// huge or endless bodies are refused without being read into memory (the
// server's RSS is measured), oversized heads and heads that never complete
// are refused with the JSON error, and keep-alive and pipelining still work.
// Latencies are printed, never asserted beyond a generous "it answers at all".

#include "tests/server/rest/shared_server.hpp"

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <memory>
#include <regex>
#include <thread>

namespace mecanumd::server_test {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point start) { return std::chrono::duration<double, std::milli>(Clock::now() - start).count(); }

// A raw TCP connection, for what no HTTP client sends.
class RawConn {
 public:
  explicit RawConn(int port) : fd_(ConnectLoopback(port)) {}
  ~RawConn() {
    if (fd_ >= 0) close(fd_);
  }
  RawConn(const RawConn&) = delete;
  RawConn& operator=(const RawConn&) = delete;

  [[nodiscard]] bool ok() const { return fd_ >= 0; }
  [[nodiscard]] int fd() const { return fd_; }
  bool Send(std::string_view bytes) const {
    while (!bytes.empty()) {
      const ssize_t n = send(fd_, bytes.data(), bytes.size(), MSG_NOSIGNAL);
      if (n <= 0) return false;
      bytes.remove_prefix(static_cast<std::size_t>(n));
    }
    return true;
  }

  struct Response {
    int status{0};  // 0: none complete before EOF or the deadline
    std::string head;
    std::string body;
    json json_body;
  };

  // Reads one whole response (head and Content-Length body); bytes after it stay buffered.
  Response Read(std::chrono::milliseconds wait) {
    const auto deadline = Clock::now() + wait;
    Response r;
    while (true) {
      const std::size_t end = buf_.find("\r\n\r\n");
      if (end != std::string::npos) {
        const std::string head = buf_.substr(0, end + 4);
        std::size_t length = 0;
        std::smatch m;
        if (std::regex_search(head, m, std::regex("\r\n[Cc]ontent-[Ll]ength: *([0-9]+)"))) length = std::stoul(m[1]);
        if (buf_.size() >= head.size() + length) {
          r.head = head;
          r.body = buf_.substr(head.size(), length);
          buf_.erase(0, head.size() + length);
          r.status = std::stoi(head.substr(9, 3));
          r.json_body = json::parse(r.body, nullptr, false);
          return r;
        }
      }
      if (!Fill(deadline)) return r;
    }
  }

  // True if the peer closes (EOF or reset) before the deadline, reading and discarding.
  bool ClosedWithin(std::chrono::milliseconds wait) {
    const auto deadline = Clock::now() + wait;
    while (Fill(deadline)) {
    }
    return eof_;
  }

 private:
  bool Fill(Clock::time_point deadline) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    if (left <= 0 || eof_) return false;
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(left)) <= 0) return false;
    char chunk[16384];
    const ssize_t n = recv(fd_, chunk, sizeof(chunk), 0);
    if (n <= 0) {
      eof_ = true;
      return false;
    }
    buf_.append(chunk, static_cast<std::size_t>(n));
    return true;
  }

  int fd_{-1};
  std::string buf_;
  bool eof_{false};
};

// One value of /metrics ("name{labels} value" or "name value").
double Metric(MecanumdProcess& server, const std::string& series) {
  httplib::Client client = server.Client();
  const auto r = client.Get("/metrics");
  if (!r) return -1;
  const std::string needle = "\n" + series + " ";
  const std::size_t at = r->body.find(needle);
  if (at == std::string::npos) return -1;
  return std::stod(r->body.substr(at + needle.size()));
}

void ExpectJsonError(const RawConn::Response& r, int status, const std::string& code) {
  EXPECT_EQ(r.status, status) << r.head << r.body;
  ASSERT_TRUE(r.json_body.is_object()) << r.body;
  EXPECT_EQ(r.json_body["error"]["code"], code) << r.body;
  EXPECT_GT(r.json_body["error"]["message"].get<std::string>().size(), 10u);
  EXPECT_NE(r.head.find("Connection: close"), std::string::npos) << r.head;
  EXPECT_NE(r.head.find("Content-Type: application/json"), std::string::npos) << r.head;
}

void ExpectStillServes(MecanumdProcess& server) {
  httplib::Client client = server.Client();
  EXPECT_EQ(Get(client, "/healthz").status, 200);
  EXPECT_EQ(Get(client, "/api/v1/state").status, 200);
}

// Slow clients: each sends a request line, then one header byte at a time.
class Trickler {
 public:
  Trickler(int port, int count) {
    for (int i = 0; i < count; ++i) {
      auto c = std::make_unique<RawConn>(port);
      if (c->ok() && c->Send("GET /api/v1/state HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ")) conns_.push_back(std::move(c));
    }
    thread_ = std::thread([this] {
      while (!stop_) {
        for (auto& c : conns_) (void)c->Send("a");
        for (int i = 0; i < 10 && !stop_; ++i) std::this_thread::sleep_for(10ms);
      }
    });
  }
  ~Trickler() {
    stop_ = true;
    thread_.join();
  }
  [[nodiscard]] std::size_t connected() const { return conns_.size(); }

 private:
  std::vector<std::unique_ptr<RawConn>> conns_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

void EStopAnswersWhileClientsTrickle(int slow_clients) {
  MecanumdProcess server;
  Trickler slow(server.port(), slow_clients);
  ASSERT_EQ(slow.connected(), static_cast<std::size_t>(slow_clients));
  // Until the server holds them all (capped at its connection limit, 256).
  const double expected_open = std::min(slow_clients, 256);
  const auto until = Clock::now() + 5s;
  while (Metric(server, "mecanumd_http_connections") < expected_open && Clock::now() < until) std::this_thread::sleep_for(20ms);
  EXPECT_GE(Metric(server, "mecanumd_http_connections"), expected_open);

  httplib::Client client = server.Client();
  const auto start = Clock::now();
  const auto r = Send(client, "POST", "/api/v1/estop", "", "");
  const double ms = MsSince(start);
  std::printf("[ measured ] POST /api/v1/estop with %d slow clients: %.2f ms\n", slow_clients, ms);
  ::testing::Test::RecordProperty("estop_ms_with_" + std::to_string(slow_clients) + "_slow_clients", std::to_string(ms));
  EXPECT_EQ(r.status, 200) << r.raw;
  EXPECT_LT(ms, 3000.0);  // generous: "it answers at all", not a latency target
  const json state = WaitForState(client, [](const json& s) { return s["estop"] == true; }, 2s);
  EXPECT_EQ(state["estop"], true);
  EXPECT_EQ(state["mode"], "estop");
}

TEST(HttpEdge, EStopAnswersWhileFortyClientsTrickleHeaders) { EStopAnswersWhileClientsTrickle(40); }

TEST(HttpEdge, EStopAnswersWhileTwoHundredClientsTrickleHeaders) { EStopAnswersWhileClientsTrickle(200); }

TEST(HttpEdge, ConnectionsOverTheCapEvictTheSlowestNotTheNewRequest) {
  MecanumdProcess server;
  Trickler slow(server.port(), 300);  // more than the 256 connections the edge keeps
  httplib::Client client = server.Client();
  const auto start = Clock::now();
  const auto r = Send(client, "POST", "/api/v1/estop", "", "");
  std::printf("[ measured ] POST /api/v1/estop with 300 slow clients (cap 256): %.2f ms\n", MsSince(start));
  EXPECT_EQ(r.status, 200) << r.raw;
  EXPECT_LE(Metric(server, "mecanumd_http_connections"), 256.0);
  EXPECT_GT(Metric(server, "mecanumd_http_connections_evicted_total"), 0.0);
  EXPECT_EQ(Get(client, "/api/v1/state").body["estop"], true);
}

// Sends `head`, then pumps `body_bytes` of body (chunked framing if `chunked`)
// from another thread until done or the server closes, while the reply is read.
// (A bare cpp-httplib 0.11.4 would read, and hold, the whole chunked body first.)
struct BigUpload {
  RawConn::Response reply;
  std::size_t sent{0};
};
BigUpload Upload(int port, const std::string& head, std::size_t body_bytes, bool chunked) {
  RawConn conn(port);
  EXPECT_TRUE(conn.ok());
  BigUpload result;
  EXPECT_TRUE(conn.Send(head));
  std::atomic<std::size_t> sent{0};
  std::thread pump([&] {
    const std::string block(1 << 20, 'x');
    const std::string chunk = chunked ? "100000\r\n" + block + "\r\n" : block;
    while (sent < body_bytes) {
      if (!conn.Send(chunk)) return;
      sent += block.size();
    }
    if (chunked) (void)conn.Send("0\r\n\r\n");
  });
  result.reply = conn.Read(10s);
  // The pump goes on until the server closes (it drains, unbuffered, for up
  // to 2 s after its refusal) or all of the body is sent.
  pump.join();
  shutdown(conn.fd(), SHUT_RDWR);
  result.sent = sent;
  return result;
}

long SettledRssKiB(int pid) {
  std::this_thread::sleep_for(200ms);
  return VmRssKiB(pid).value_or(-1);
}

TEST(HttpEdge, ChunkedBodyOf64MiBIsRefusedUnread) {
  MecanumdProcess server;
  ExpectStillServes(server);  // warm up the workers and buffers before measuring
  const long before = SettledRssKiB(server.pid());
  const BigUpload up = Upload(server.port(),
                              "POST /api/v1/cmd/twist HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
                              "Transfer-Encoding: chunked\r\n\r\n",
                              64u << 20, true);
  const long after = SettledRssKiB(server.pid());
  std::printf("[ measured ] 64 MiB chunked POST: %zu MiB sent before the close; server RSS %ld -> %ld KiB (%+ld KiB)\n",
              up.sent >> 20, before, after, after - before);
  ExpectJsonError(up.reply, 411, "length_required");
  EXPECT_NE(up.reply.json_body["error"]["message"].get<std::string>().find("Content-Length"), std::string::npos);
  ASSERT_GT(before, 0);
  EXPECT_LT(after - before, 8 * 1024) << "RSS grew from " << before << " to " << after << " KiB";
  EXPECT_GE(Metric(server, "mecanumd_http_refused_total{reason=\"length_required\"}"), 1.0);
  ExpectStillServes(server);
  httplib::Client client = server.Client();
  EXPECT_EQ(Get(client, "/api/v1/state").body["mode"], "idle");  // the twist did not happen
}

TEST(HttpEdge, ContentLengthOf64MiBIsRefusedUnread) {
  MecanumdProcess server;
  ExpectStillServes(server);
  const long before = SettledRssKiB(server.pid());
  const BigUpload up = Upload(server.port(),
                              "POST /api/v1/cmd/twist HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
                              "Content-Length: 67108864\r\n\r\n",
                              64u << 20, false);
  const long after = SettledRssKiB(server.pid());
  std::printf("[ measured ] Content-Length 64 MiB POST: %zu MiB sent before the close; server RSS %ld -> %ld KiB (%+ld KiB)\n",
              up.sent >> 20, before, after, after - before);
  ExpectJsonError(up.reply, 413, "payload_too_large");
  ASSERT_GT(before, 0);
  EXPECT_LT(after - before, 8 * 1024) << "RSS grew from " << before << " to " << after << " KiB";
  EXPECT_GE(Metric(server, "mecanumd_http_refused_total{reason=\"payload_too_large\"}"), 1.0);
  ExpectStillServes(server);
}

TEST(HttpEdge, ExpectContinueIsAnsweredOnceAndTooLargeIsRefusedBeforeTheBody) {
  MecanumdProcess& server = SharedServer();
  {
    RawConn c(server.port());
    const std::string body = R"({"vx":0.05})";
    ASSERT_TRUE(c.Send("POST /api/v1/kinematics/inverse HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\nExpect: 100-continue\r\n"
                       "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n"));
    const auto cont = c.Read(2s);
    EXPECT_EQ(cont.status, 100) << cont.head;
    ASSERT_TRUE(c.Send(body));
    const auto r = c.Read(2s);
    EXPECT_EQ(r.status, 200) << r.head << r.body;  // not a second 100
    EXPECT_TRUE(r.json_body.contains("wheel_speeds_rad_s")) << r.body;
  }
  {
    RawConn c(server.port());
    ASSERT_TRUE(c.Send("POST /api/v1/cmd/twist HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\nExpect: 100-continue\r\n"
                       "Content-Length: 1000000\r\n\r\n"));
    ExpectJsonError(c.Read(2s), 413, "payload_too_large");
  }
}

TEST(HttpEdge, OversizedHeaderLineIs431) {
  MecanumdProcess& server = SharedServer();
  RawConn c(server.port());
  ASSERT_TRUE(c.Send("GET /api/v1/state HTTP/1.1\r\nHost: 127.0.0.1\r\nCookie: " + std::string(9000, 'c')));  // no end of line ever
  const auto r = c.Read(3s);
  ExpectJsonError(r, 431, "header_too_large");
  EXPECT_NE(r.json_body["error"]["message"].get<std::string>().find("Cookie"), std::string::npos) << r.body;
  ExpectStillServes(server);
}

TEST(HttpEdge, OversizedHeaderBlockIs431) {
  MecanumdProcess& server = SharedServer();
  RawConn c(server.port());
  std::string head = "GET /api/v1/state HTTP/1.1\r\nHost: 127.0.0.1\r\n";
  for (int i = 0; i < 300; ++i) head += "X-Header-" + std::to_string(i) + ": " + std::string(60, 'v') + "\r\n";  // ~22 KiB
  head += "\r\n";
  (void)c.Send(head);  // the server may refuse and close before it has all of it
  ExpectJsonError(c.Read(3s), 431, "header_too_large");
  ExpectStillServes(server);
}

TEST(HttpEdge, OverlongRequestLineIs414) {
  MecanumdProcess& server = SharedServer();
  RawConn c(server.port());
  (void)c.Send("GET /" + std::string(20000, 'a') + " HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
  ExpectJsonError(c.Read(3s), 414, "uri_too_long");
  ExpectStillServes(server);
}

TEST(HttpEdge, InvalidContentLengthIs400) {
  MecanumdProcess& server = SharedServer();
  RawConn c(server.port());
  ASSERT_TRUE(c.Send("POST /api/v1/cmd/twist HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\nContent-Length: 12abc\r\n\r\n{}"));
  const auto r = c.Read(3s);
  ExpectJsonError(r, 400, "bad_request");
  EXPECT_NE(r.json_body["error"]["message"].get<std::string>().find("Content-Length"), std::string::npos) << r.body;
}

TEST(HttpEdge, HeadThatNeverCompletesIs408AndAnIdleConnectionCloses) {
  MecanumdProcess& server = SharedServer();
  RawConn partial(server.port());
  RawConn idle(server.port());
  ASSERT_TRUE(partial.Send("GET /api/v1/state HTTP/1.1\r\nHost: 127.0.0.1\r\n"));
  const auto start = Clock::now();
  const auto r = partial.Read(15s);  // the deadline is 5 s; generous bound
  std::printf("[ measured ] incomplete head answered 408 after %.0f ms (deadline 5 s)\n", MsSince(start));
  ExpectJsonError(r, 408, "request_timeout");
  EXPECT_TRUE(partial.ClosedWithin(5s));
  EXPECT_TRUE(idle.ClosedWithin(10s));  // nothing was asked: closed without a reply
  ExpectStillServes(server);
  EXPECT_GE(Metric(server, "mecanumd_http_timeouts_total{kind=\"request\"}"), 1.0);
  EXPECT_GE(Metric(server, "mecanumd_http_timeouts_total{kind=\"idle\"}"), 1.0);
}

TEST(HttpEdge, PipelinedRequestsAreAnsweredInOrderOnOneConnection) {
  MecanumdProcess& server = SharedServer();
  RawConn c(server.port());
  const std::string twist = R"({"vx":0.1})";
  ASSERT_TRUE(c.Send("GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"
                     "POST /api/v1/kinematics/inverse HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\nContent-Length: " +
                     std::to_string(twist.size()) + "\r\n\r\n" + twist +
                     "GET /api/v1/nothing-here HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"
                     "GET /api/v1/info HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"));
  const auto a = c.Read(3s);
  const auto b = c.Read(3s);
  const auto d = c.Read(3s);
  const auto e = c.Read(3s);
  EXPECT_EQ(a.status, 200);
  EXPECT_EQ(b.status, 200);
  EXPECT_TRUE(b.json_body.contains("wheel_speeds_rad_s")) << b.body;
  EXPECT_EQ(d.status, 404);
  EXPECT_EQ(d.json_body["error"]["code"], "not_found");
  EXPECT_EQ(e.status, 200);
  EXPECT_TRUE(e.json_body.contains("version")) << e.body;
  // Still open (keep-alive), and served again later.
  std::this_thread::sleep_for(200ms);
  ASSERT_TRUE(c.Send("GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n"));
  const auto f = c.Read(3s);
  EXPECT_EQ(f.status, 200);
  EXPECT_NE(f.head.find("Connection: close"), std::string::npos) << f.head;
  EXPECT_TRUE(c.ClosedWithin(3s));
}

TEST(HttpEdge, KeepAliveClientReusesOneConnection) {
  MecanumdProcess server;
  const double accepted_before = Metric(server, "mecanumd_http_connections_accepted_total");
  httplib::Client client = server.Client();
  client.set_keep_alive(true);
  for (int i = 0; i < 20; ++i) ASSERT_EQ(Get(client, "/api/v1/state").status, 200) << i;
  client.stop();
  const double accepted_after = Metric(server, "mecanumd_http_connections_accepted_total");
  // One for the 20 requests, one for the second /metrics read.
  EXPECT_EQ(accepted_after - accepted_before, 2.0);
}

TEST(HttpEdge, BodilessPostEStopWorksRawAndWithCurl) {
  MecanumdProcess server;
  {
    RawConn c(server.port());
    ASSERT_TRUE(c.Send("POST /api/v1/estop HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"));  // no Content-Length at all
    const auto r = c.Read(3s);
    EXPECT_EQ(r.status, 200) << r.head << r.body;
    EXPECT_EQ(r.json_body["accepted"], true) << r.body;
  }
  httplib::Client client = server.Client();
  EXPECT_EQ(WaitForState(client, [](const json& s) { return s["estop"] == true; }, 2s)["estop"], true);
  EXPECT_EQ(Send(client, "DELETE", "/api/v1/estop", "", "").status, 200);
  if (access("/usr/bin/curl", X_OK) != 0) GTEST_SKIP() << "no /usr/bin/curl";
  const std::string cmd = "/usr/bin/curl -s -m 5 -o /dev/null -w '%{http_code}' -X POST " + server.url() + "/api/v1/estop";
  FILE* p = popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  char code[16] = {};
  const std::size_t n = fread(code, 1, sizeof(code) - 1, p);
  pclose(p);
  EXPECT_EQ(std::string(code, n), "200");
  EXPECT_EQ(WaitForState(client, [](const json& s) { return s["estop"] == true; }, 2s)["estop"], true);
}

}  // namespace
}  // namespace mecanumd::server_test
