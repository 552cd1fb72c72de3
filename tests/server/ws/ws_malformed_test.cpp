// The catalogue of malformed WebSocket input against the real mecanumd
// binary: bad messages (the REST classes: syntax, types, non-finite and huge
// numbers, unknown and missing fields, deep nesting, huge arrays, wrong wheel
// counts) and bad frames (binary, fragments, reserved bits and opcodes,
// unmasked, oversize, invalid UTF-8, bad close frames), plus floods. Each gets
// its error message (the connection stays usable) or its close code (a new
// connection works), and changes nothing: GET /api/v1/state and /config are
// the same before and after. The frames are written by hand on a raw socket,
// so that what no WebSocket library would send can be sent. The table is also
// docs/reliability.md's WebSocket catalogue (DocsTableIsCurrent).

#include "tests/server/support/doc_table.hpp"
#include "tests/server/support/mecanumd_process.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

namespace mecanumd::server_test {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

enum Opcode : std::uint8_t { kCont = 0x0, kText = 0x1, kBinary = 0x2, kClose = 0x8, kPing = 0x9, kPong = 0xA };

/// One frame as the client writes it; anything may be wrong in it.
struct Frame {
  bool fin{true};
  std::uint8_t rsv{0};  ///< the three RSV bits (0..7)
  std::uint8_t opcode{kText};
  std::string payload;
  bool masked{true};
  std::optional<std::uint64_t> declared_length{};  ///< a length field that lies (payload sent as is)
};

std::string Encode(const Frame& f) {
  std::string out;
  out += static_cast<char>((f.fin ? 0x80 : 0) | ((f.rsv & 7) << 4) | (f.opcode & 0x0F));
  const std::uint64_t n = f.declared_length.value_or(f.payload.size());
  const char mask_bit = f.masked ? static_cast<char>(0x80) : 0;
  if (n < 126) {
    out += static_cast<char>(mask_bit | static_cast<char>(n));
  } else if (n <= 0xFFFF) {
    out += static_cast<char>(mask_bit | 126);
    out += static_cast<char>(n >> 8);
    out += static_cast<char>(n & 0xFF);
  } else {
    out += static_cast<char>(mask_bit | 127);
    for (int i = 7; i >= 0; --i) out += static_cast<char>((n >> (8 * i)) & 0xFF);
  }
  const unsigned char key[4] = {0x37, 0xFA, 0x21, 0x3D};
  if (f.masked) out.append(reinterpret_cast<const char*>(key), 4);
  for (std::size_t i = 0; i < f.payload.size(); ++i) {
    out += f.masked ? static_cast<char>(f.payload[i] ^ static_cast<char>(key[i % 4])) : f.payload[i];
  }
  return out;
}

/// A WebSocket client on a raw TCP socket: the upgrade by hand, frames as
/// given, and the server's frames parsed (text messages, the close code).
class RawWs {
 public:
  explicit RawWs(int port) : fd_(ConnectLoopback(port)) {
    if (fd_ < 0) return;
    const std::string upgrade = "GET /api/v1/ws HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
                                "\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
                                "Sec-WebSocket-Version: 13\r\n\r\n";
    Write(upgrade);
    const auto deadline = Clock::now() + 3s;
    while (in_.find("\r\n\r\n") == std::string::npos && Fill(deadline)) {
    }
    const std::size_t end = in_.find("\r\n\r\n");
    if (end == std::string::npos || in_.rfind("HTTP/1.1 101", 0) != 0) return;
    in_.erase(0, end + 4);
    upgraded_ = true;
  }
  ~RawWs() {
    if (fd_ >= 0) close(fd_);
  }
  RawWs(const RawWs&) = delete;
  RawWs& operator=(const RawWs&) = delete;

  [[nodiscard]] bool upgraded() const { return upgraded_; }
  void Send(const Frame& f) { Write(Encode(f)); }
  void Text(const std::string& text) { Send(Frame{true, 0, kText, text}); }
  void Write(const std::string& bytes) {
    std::size_t sent = 0;
    while (sent < bytes.size()) {
      const ssize_t n = send(fd_, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
      if (n <= 0) return;  // the server closed: what it sent is still read
      sent += static_cast<std::size_t>(n);
    }
  }

  /// The next text message that is not telemetry or hello; nullopt at close or timeout.
  std::optional<json> NextReply(std::chrono::milliseconds timeout = 3000ms) {
    const auto deadline = Clock::now() + timeout;
    while (true) {
      auto frame = NextFrame(deadline);
      if (!frame) return std::nullopt;
      if (frame->first != kText) continue;
      json j = json::parse(frame->second, nullptr, false);
      if (j.is_object() && (j["type"] == "telemetry" || j["type"] == "hello")) continue;
      return j;
    }
  }

  /// Reads until the server's close frame; its code (0 for none: TCP closed), nullopt on timeout.
  std::optional<int> WaitClose(std::chrono::milliseconds timeout = 3000ms) {
    const auto deadline = Clock::now() + timeout;
    while (true) {
      if (close_code_) return close_code_;
      if (eof_) return 0;
      if (!NextFrame(deadline) && !close_code_ && !eof_) return std::nullopt;
    }
  }

 private:
  bool Fill(Clock::time_point deadline) {
    if (eof_) return false;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    if (left <= 0) return false;
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, static_cast<int>(left)) <= 0) return false;
    char buf[65536];
    const ssize_t n = recv(fd_, buf, sizeof buf, 0);
    if (n <= 0) {
      eof_ = true;
      return false;
    }
    in_.append(buf, static_cast<std::size_t>(n));
    return true;
  }

  // One whole server frame (opcode, payload); a close frame records its code.
  std::optional<std::pair<int, std::string>> NextFrame(Clock::time_point deadline) {
    while (true) {
      if (in_.size() >= 2) {
        const auto b1 = static_cast<unsigned char>(in_[1]);
        std::size_t header = 2;
        std::uint64_t n = b1 & 0x7F;
        if (n == 126 && in_.size() >= 4) {
          n = (static_cast<unsigned char>(in_[2]) << 8) | static_cast<unsigned char>(in_[3]);
          header = 4;
        } else if (n == 127 && in_.size() >= 10) {
          n = 0;
          for (int i = 0; i < 8; ++i) n = (n << 8) | static_cast<unsigned char>(in_[2 + i]);
          header = 10;
        }
        if ((b1 & 0x7F) < 126 || header > 2) {
          if (in_.size() >= header + n) {
            const int opcode = static_cast<unsigned char>(in_[0]) & 0x0F;
            std::string payload = in_.substr(header, n);
            in_.erase(0, header + n);
            if (opcode == kClose) {
              close_code_ = payload.size() >= 2 ? (static_cast<unsigned char>(payload[0]) << 8) | static_cast<unsigned char>(payload[1]) : 1005;
            }
            return std::make_pair(opcode, std::move(payload));
          }
        }
      }
      if (!Fill(deadline)) return std::nullopt;
    }
  }

  int fd_{-1};
  bool upgraded_{false};
  bool eof_{false};
  std::optional<int> close_code_;
  std::string in_;
};

/// What the server must answer.
struct Expect {
  std::string error_code;  ///< an error message with this code ("" when a close is expected)
  std::optional<std::string> field{};
  int close_code{0};  ///< the close code when the server must close the connection
};
Expect Error(std::string code, std::optional<std::string> field = std::nullopt) { return Expect{std::move(code), std::move(field), 0}; }
Expect Closes(int code) { return Expect{"", std::nullopt, code}; }

struct WsCase {
  const char* name;
  const char* kind;
  std::string shown;             ///< what was sent, for the docs
  std::vector<Frame> frames;     ///< sent in order
  Expect expect;
  int replies{1};                ///< error messages expected (a flood: one per message, any of the codes below)
  std::set<std::string> flood_codes{};
};

void PrintTo(const WsCase& c, std::ostream* os) { *os << c.name; }

WsCase Msg(const char* name, const char* kind, std::string text, Expect e) {
  return WsCase{name, kind, text, {Frame{true, 0, kText, text}}, std::move(e)};
}
WsCase Frames(const char* name, const char* kind, std::string shown, std::vector<Frame> frames, Expect e) {
  return WsCase{name, kind, std::move(shown), std::move(frames), std::move(e)};
}
WsCase Flood(const char* name, std::string text, int count, std::set<std::string> codes) {
  std::vector<Frame> frames(static_cast<std::size_t>(count), Frame{true, 0, kText, text});
  WsCase c{name, "flood", std::to_string(count) + " x " + text, std::move(frames), Error(*codes.begin()), count, std::move(codes)};
  return c;
}

std::string Deep(int depth) { return std::string(static_cast<std::size_t>(depth), '[') + std::string(static_cast<std::size_t>(depth), ']'); }
std::string Numbers(int n) {
  std::string s = "[";
  for (int i = 0; i < n; ++i) s += i == 0 ? "1" : ",1";
  return s + "]";
}

constexpr int kMaxMessageBytes = 65536;  // websocket.max_message_bytes of the default preset

std::vector<WsCase> Catalogue() {
  const std::string big_pad(kMaxMessageBytes, 'x');
  return {
      // Syntax and shape.
      Msg("NotJson", "syntax", "not json", Error("invalid_json")),
      Msg("TruncatedJson", "syntax", R"({"type":"twist","vx":0.1)", Error("invalid_json")),
      Msg("EmptyMessage", "syntax", "", Error("invalid_body")),
      Msg("NaNLiteral", "syntax", R"({"type":"twist","vx":NaN})", Error("invalid_json")),
      Msg("ArrayMessage", "syntax", "[1,2]", Error("invalid_body")),
      Msg("StringMessage", "syntax", R"("twist")", Error("invalid_body")),
      Msg("NullMessage", "syntax", "null", Error("invalid_body")),
      Msg("DeepNesting", "syntax", Deep(100), Error("invalid_json")),
      Msg("DeepInField", "syntax", R"({"type":"twist","vx":)" + Deep(40) + "}", Error("invalid_json")),
      // Fields and types.
      Msg("MissingType", "fields", R"({"id":1})", Error("missing_field", "type")),
      Msg("TypeNotString", "fields", R"({"type":7,"id":2})", Error("invalid_type", "type")),
      Msg("UnknownType", "fields", R"({"type":"fly","id":3})", Error("unknown_type", "type")),
      Msg("TypeWrongCase", "fields", R"({"type":"Twist","vx":0.1})", Error("unknown_type", "type")),
      Msg("TwistStringSpeed", "fields", R"({"type":"twist","vx":"fast","id":4})", Error("invalid_type", "vx")),
      Msg("TwistNullSpeed", "fields", R"({"type":"twist","wz":null})", Error("invalid_type", "wz")),
      Msg("TwistUnknownField", "fields", R"({"type":"twist","vx":0.1,"bogus":1})", Error("unknown_field", "bogus")),
      Msg("TwistBadFrame", "fields", R"({"type":"twist","vx":0.1,"frame":"moon"})", Error("invalid_value", "frame")),
      Msg("StopWithField", "fields", R"({"type":"stop","now":true})", Error("unknown_field", "now")),
      Msg("EStopWithField", "fields", R"({"type":"estop","force":1})", Error("unknown_field", "force")),
      Msg("PingIdObject", "fields", R"({"type":"ping","id":{"a":1}})", Error("invalid_type", "id")),
      Msg("SubscribeRateString", "fields", R"({"type":"subscribe","rate_hz":"fast"})", Error("invalid_type", "rate_hz")),
      Msg("SubscribeRateZero", "fields", R"({"type":"subscribe","rate_hz":0})", Error("out_of_range", "rate_hz")),
      Msg("SubscribeRateNegative", "fields", R"({"type":"subscribe","rate_hz":-5})", Error("out_of_range", "rate_hz")),
      // Numbers.
      Msg("TwistOverflow", "numbers", R"({"type":"twist","vx":1e400})", Error("not_finite", "vx")),
      Msg("TwistHuge", "numbers", R"({"type":"twist","vx":1e6})", Error("out_of_range", "vx")),
      Msg("TwistYawHuge", "numbers", R"({"type":"twist","wz":-1e9})", Error("out_of_range", "wz")),
      Msg("SubscribeRateOverflow", "numbers", R"({"type":"subscribe","rate_hz":1e400})", Error("not_finite", "rate_hz")),
      // Wheels.
      Msg("WheelsTooFew", "wheels", R"({"type":"wheels","wheel_speeds_rad_s":[1,1,1]})", Error("wrong_wheel_count", "wheel_speeds_rad_s")),
      Msg("WheelsTooMany", "wheels", R"({"type":"wheels","wheel_speeds_rad_s":[1,1,1,1,1]})", Error("wrong_wheel_count", "wheel_speeds_rad_s")),
      Msg("WheelsHugeArray", "wheels", R"({"type":"wheels","wheel_speeds_rad_s":)" + Numbers(10000) + "}", Error("wrong_wheel_count", "wheel_speeds_rad_s")),
      Msg("WheelsStringEntry", "wheels", R"({"type":"wheels","wheel_speeds_rad_s":[1,"2",1,1]})", Error("invalid_type", "wheel_speeds_rad_s/1")),
      Msg("WheelsMissing", "wheels", R"({"type":"wheels"})", Error("missing_field", "wheel_speeds_rad_s")),
      // Frames.
      Frames("BinaryFrame", "frames", "binary 01 02 03", {Frame{true, 0, kBinary, std::string("\x01\x02\x03", 3)}}, Error("binary_not_supported")),
      Frames("BinaryJson", "frames", R"(binary {"type":"estop"})", {Frame{true, 0, kBinary, R"({"type":"estop"})"}}, Error("binary_not_supported")),
      Frames("FragmentedBadJson", "frames", R"(text {"type": + continuation "twist",)",
             {Frame{false, 0, kText, R"({"type":)"}, Frame{true, 0, kCont, R"("twist",)"}}, Error("invalid_json")),
      Frames("FragmentedUnknownField", "frames", R"(text {"type":"twist", + continuation "spin":1})",
             {Frame{false, 0, kText, R"({"type":"twist",)"}, Frame{true, 0, kCont, R"("spin":1})"}}, Error("unknown_field", "spin")),
      Frames("ContinuationFirst", "frames", "continuation frame with no message started", {Frame{true, 0, kCont, "{}"}}, Closes(1002)),
      Frames("TextInsideFragments", "frames", "text (fin=0), then a new text frame",
             {Frame{false, 0, kText, R"({"type":)"}, Frame{true, 0, kText, R"({"type":"ping"})"}}, Closes(1002)),
      Frames("FragmentedPing", "frames", "ping with fin=0", {Frame{false, 0, kPing, "x"}}, Closes(1002)),
      Frames("ControlFrameTooLong", "frames", "ping with 126 bytes", {Frame{true, 0, kPing, std::string(126, 'p')}}, Closes(1002)),
      Frames("ReservedOpcode", "frames", "opcode 0x3", {Frame{true, 0, 0x3, "{}"}}, Closes(1002)),
      Frames("ReservedControlOpcode", "frames", "opcode 0xB", {Frame{true, 0, 0xB, ""}}, Closes(1002)),
      Frames("RsvBitsSet", "frames", "text with RSV1 (no extension agreed)", {Frame{true, 4, kText, R"({"type":"ping"})"}}, Closes(1002)),
      Frames("UnmaskedFrame", "frames", "text frame without a mask", {Frame{true, 0, kText, R"({"type":"ping"})", false}}, Closes(1002)),
      Frames("InvalidUtf8Text", "frames", "text frame with bytes FF FE", {Frame{true, 0, kText, "{\"type\":\"\xff\xfe\"}"}}, Closes(1007)),
      Frames("CloseCodeInvalid", "frames", "close frame with code 999", {Frame{true, 0, kClose, std::string("\x03\xe7", 2)}}, Closes(1002)),
      Frames("CloseOneBytePayload", "frames", "close frame with a 1-byte payload", {Frame{true, 0, kClose, "x"}}, Closes(1002)),
      // Size.
      Msg("OversizeMessage", "size", R"({"type":"ping","pad":")" + big_pad + "\"}", Closes(1009)),
      Frames("OversizeDeclaredLength", "size", "a frame header declaring 2^62 bytes",
             {Frame{true, 0, kText, "{", true, std::uint64_t{1} << 62}}, Closes(1009)),
      Frames("OversizeInFragments", "size", "3 fragments of 30000 bytes (over 65536 in all)",
             {Frame{false, 0, kText, std::string(30000, ' ')}, Frame{false, 0, kCont, std::string(30000, ' ')},
              Frame{true, 0, kCont, std::string(30000, ' ')}},
             Closes(1009)),
      // Floods: every message answered (an error, or rate_limited past the command budget).
      Flood("FloodOfBadJson", "{", 500, {"invalid_json"}),
      Flood("FloodOfBadTwists", R"({"type":"twist","vx":"fast"})", 500, {"invalid_type", "rate_limited"}),
  };
}

MecanumdProcess& Server() {
  static std::unique_ptr<MecanumdProcess> server = std::make_unique<MecanumdProcess>();
  return *server;
}

class MalformedWs : public ::testing::TestWithParam<WsCase> {};

TEST_P(MalformedWs, GetsItsErrorOrCloseAndChangesNothing) {
  const WsCase& c = GetParam();
  httplib::Client http = Server().Client();
  const json before = ObservableState(http);

  RawWs ws(Server().ws_port());
  ASSERT_TRUE(ws.upgraded());
  for (const Frame& f : c.frames) ws.Send(f);

  if (c.expect.close_code != 0) {
    const auto code = ws.WaitClose();
    ASSERT_TRUE(code) << "not closed";
    EXPECT_EQ(*code, c.expect.close_code);
  } else {
    for (int i = 0; i < c.replies; ++i) {
      const auto e = ws.NextReply();
      ASSERT_TRUE(e) << "reply " << i << " of " << c.replies << " missing";
      ASSERT_EQ((*e)["type"], "error") << e->dump();
      if (c.flood_codes.empty()) {
        EXPECT_EQ((*e)["code"], c.expect.error_code) << e->dump();
        if (c.expect.field) {
          EXPECT_EQ((*e)["field"], *c.expect.field) << e->dump();
        }
      } else {
        EXPECT_TRUE(c.flood_codes.count((*e)["code"].get<std::string>())) << e->dump();
      }
      EXPECT_FALSE((*e)["message"].get<std::string>().empty());
    }
    // The connection still works. After a flood the client's message budget
    // may still be spent (a refill of the burst takes 0.2 s at the default
    // rate): wait for it rather than race it.
    if (std::string_view(c.kind) == "flood") std::this_thread::sleep_for(400ms);
    ws.Text(R"({"type":"ping","id":"after"})");
    const auto pong = ws.NextReply();
    ASSERT_TRUE(pong);
    EXPECT_EQ(*pong, (json{{"type", "pong"}, {"id", "after"}}));
  }

  std::this_thread::sleep_for(20ms);
  EXPECT_EQ(ObservableState(http), before);
  // The server still serves: REST, and a new WebSocket client.
  EXPECT_EQ(Get(http, "/healthz").status, 200);
  RawWs next(Server().ws_port());
  ASSERT_TRUE(next.upgraded());
  next.Text(R"({"type":"ping","id":1})");
  const auto pong = next.NextReply();
  ASSERT_TRUE(pong);
  EXPECT_EQ((*pong)["type"], "pong");
}

INSTANTIATE_TEST_SUITE_P(Catalogue, MalformedWs, ::testing::ValuesIn(Catalogue()),
                         [](const ::testing::TestParamInfo<WsCase>& info) { return std::string(info.param.name); });

TEST(MalformedWsCatalogue, HasAtLeastThirtyCasesWithUniqueNames) {
  const auto all = Catalogue();
  EXPECT_GE(all.size(), 30u);
  std::set<std::string> names;
  for (const WsCase& c : all) EXPECT_TRUE(names.insert(c.name).second) << c.name;
}

std::string CatalogueMarkdown() {
  std::string out = "| # | Class | Case | Sent | Answer | Field |\n|---|---|---|---|---|---|\n";
  int n = 0;
  for (const WsCase& c : Catalogue()) {
    std::string answer;
    if (c.expect.close_code != 0) {
      answer = "close " + std::to_string(c.expect.close_code);
    } else {
      answer = "error";
      for (const std::string& code : c.flood_codes.empty() ? std::set<std::string>{c.expect.error_code} : c.flood_codes) {
        answer += (answer == "error" ? " `" : " or `") + code + "`";
      }
      if (c.replies > 1) answer += " (each message)";
    }
    const bool is_text = c.frames.size() == 1 && c.frames[0].opcode == kText && c.kind != std::string("flood");
    out += "| " + std::to_string(++n) + " | " + c.kind + " | " + c.name + " | " + (is_text ? CodeCell(c.shown, 60) : c.shown.substr(0, 70)) +
           " | " + answer + " | " + (c.expect.field ? CodeCell(*c.expect.field, 40) : "") + " |\n";
  }
  return out;
}

TEST(MalformedWsCatalogue, DocsTableIsCurrent) {
  CheckGeneratedDocTable(SourceDir(), "docs/reliability.md", "ws-catalogue", CatalogueMarkdown());
}

}  // namespace
}  // namespace mecanumd::server_test
