// The catalogue of malformed requests: each gets the right status and error
// code in the one error shape, and changes nothing (state and config are the
// same before and after).

#include "tests/server/rest/shared_server.hpp"

#include <gtest/gtest.h>

#include <thread>

namespace mecanumd::server_test {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

struct Malformed {
  const char* name;
  std::string method;
  std::string path;
  std::string body;
  std::string content_type;  // "" sends no Content-Type
  int status;
  std::string code;
  std::optional<std::string> field;
};

// gtest prints the case by name instead of a hex dump.
void PrintTo(const Malformed& m, std::ostream* os) { *os << m.name << " (" << m.method << " " << m.path << ")"; }

std::string Deep(int depth) { return std::string(static_cast<std::size_t>(depth), '[') + std::string(static_cast<std::size_t>(depth), ']'); }

std::string FourWheelPatch(const std::string& wheel_fields) {
  std::string w = "{" + wheel_fields + "}";
  return R"({"wheels":[)" + w + "," + w + "," + w + "," + w + "]}";
}

const std::string kJson = "application/json";

std::vector<Malformed> Catalogue() {
  return {
      // Body syntax and shape.
      {"TwistInvalidJson", "POST", "/api/v1/cmd/twist", R"({"vx": )", kJson, 400, "invalid_json", std::nullopt},
      {"TwistTrailingGarbage", "POST", "/api/v1/cmd/twist", R"({"vx":0.1} x)", kJson, 400, "invalid_json", std::nullopt},
      {"TwistBodyIsArray", "POST", "/api/v1/cmd/twist", "[0.1, 0, 0]", kJson, 400, "invalid_body", std::nullopt},
      {"TwistBodyIsString", "POST", "/api/v1/cmd/twist", R"("forward")", kJson, 400, "invalid_body", std::nullopt},
      {"TwistEmptyBody", "POST", "/api/v1/cmd/twist", "", kJson, 400, "missing_body", std::nullopt},
      {"TwistNestedTooDeep", "POST", "/api/v1/cmd/twist", Deep(200), kJson, 400, "invalid_json", std::nullopt},
      // Types, ranges, finiteness.
      {"TwistStringForNumber", "POST", "/api/v1/cmd/twist", R"({"vx":"0.3"})", kJson, 400, "invalid_type", "vx"},
      {"TwistNullForNumber", "POST", "/api/v1/cmd/twist", R"({"vy":null})", kJson, 400, "invalid_type", "vy"},
      {"TwistBoolForNumber", "POST", "/api/v1/cmd/twist", R"({"wz":true})", kJson, 400, "invalid_type", "wz"},
      {"TwistArrayForNumber", "POST", "/api/v1/cmd/twist", R"({"vx":[1]})", kJson, 400, "invalid_type", "vx"},
      {"TwistOverflowingNumber", "POST", "/api/v1/cmd/twist", R"({"vx":1e400})", kJson, 400, "not_finite", "vx"},
      {"TwistNegativeOverflow", "POST", "/api/v1/cmd/twist", R"({"vx":0.1,"wz":-1e400})", kJson, 400, "not_finite", "wz"},
      {"TwistOutOfRange", "POST", "/api/v1/cmd/twist", R"({"vx":1e6})", kJson, 400, "out_of_range", "vx"},
      {"TwistUnknownField", "POST", "/api/v1/cmd/twist", R"({"vx":0.1,"vz":1})", kJson, 400, "unknown_field", "vz"},
      {"TwistBadFrame", "POST", "/api/v1/cmd/twist", R"({"vx":0.1,"frame":"map"})", kJson, 400, "invalid_value", "frame"},
      {"TwistFrameNotString", "POST", "/api/v1/cmd/twist", R"({"vx":0.1,"frame":1})", kJson, 400, "invalid_type", "frame"},
      // Media type and size.
      {"TwistNoContentType", "POST", "/api/v1/cmd/twist", R"({"vx":0.1})", "", 415, "unsupported_media_type", std::nullopt},
      {"TwistTextPlain", "POST", "/api/v1/cmd/twist", R"({"vx":0.1})", "text/plain", 415, "unsupported_media_type", std::nullopt},
      {"TwistFormEncoded", "POST", "/api/v1/cmd/twist", "vx=0.1", "application/x-www-form-urlencoded", 415, "unsupported_media_type", std::nullopt},
      {"TwistBodyTooLarge", "POST", "/api/v1/cmd/twist", R"({"vx":0.1,"pad":")" + std::string(70000, 'a') + "\"}", kJson, 413, "payload_too_large", std::nullopt},
      // Wheels.
      {"WheelsTooFew", "POST", "/api/v1/cmd/wheels", R"({"wheel_speeds_rad_s":[1,1,1]})", kJson, 400, "wrong_wheel_count", "wheel_speeds_rad_s"},
      {"WheelsTooMany", "POST", "/api/v1/cmd/wheels", R"({"wheel_speeds_rad_s":[1,1,1,1,1]})", kJson, 400, "wrong_wheel_count", "wheel_speeds_rad_s"},
      {"WheelsStringEntry", "POST", "/api/v1/cmd/wheels", R"({"wheel_speeds_rad_s":[1,1,"2",1]})", kJson, 400, "invalid_type", "wheel_speeds_rad_s/2"},
      {"WheelsOverflowEntry", "POST", "/api/v1/cmd/wheels", R"({"wheel_speeds_rad_s":[1,1,1,1e999]})", kJson, 400, "not_finite", std::nullopt},
      {"WheelsNotArray", "POST", "/api/v1/cmd/wheels", R"({"wheel_speeds_rad_s":5})", kJson, 400, "invalid_type", "wheel_speeds_rad_s"},
      {"WheelsMissingField", "POST", "/api/v1/cmd/wheels", "{}", kJson, 400, "missing_field", "wheel_speeds_rad_s"},
      {"WheelsMisspelledField", "POST", "/api/v1/cmd/wheels", R"({"wheel_speed_rad_s":[1,1,1,1]})", kJson, 400, "missing_field", "wheel_speeds_rad_s"},
      // Commands with optional bodies.
      {"StopUnknownField", "POST", "/api/v1/cmd/stop", R"({"now":true})", kJson, 400, "unknown_field", "now"},
      {"EStopTextBody", "POST", "/api/v1/estop", "stop!", "text/plain", 415, "unsupported_media_type", std::nullopt},
      {"EStopBodyNotObject", "POST", "/api/v1/estop", "[]", kJson, 400, "invalid_body", std::nullopt},
      {"OdometryStringX", "POST", "/api/v1/odometry/reset", R"({"x":"1"})", kJson, 400, "invalid_type", "x"},
      {"OdometryOverflowTheta", "POST", "/api/v1/odometry/reset", R"({"theta":1e400})", kJson, 400, "not_finite", "theta"},
      {"OdometryUnknownField", "POST", "/api/v1/odometry/reset", R"({"x":1,"heading":0})", kJson, 400, "unknown_field", "heading"},
      // Config patches.
      {"PatchNegativeWatchdog", "PATCH", "/api/v1/config", R"({"limits":{"watchdog_s":-1}})", kJson, 400, "invalid_config", "/limits/watchdog_s"},
      {"PatchStringLimit", "PATCH", "/api/v1/config", R"({"limits":{"stop_decel_rad_s2":"fast"}})", kJson, 400, "invalid_config", "/limits/stop_decel_rad_s2"},
      {"PatchNullLimit", "PATCH", "/api/v1/config", R"({"limits":{"watchdog_s":null}})", kJson, 400, "invalid_type", "/limits/watchdog_s"},
      {"PatchUnknownTopField", "PATCH", "/api/v1/config", R"({"turbo":true})", kJson, 400, "invalid_config", "/turbo"},
      {"PatchUnknownLimit", "PATCH", "/api/v1/config", R"({"limits":{"max_speed":1}})", kJson, 400, "invalid_config", "/limits/max_speed"},
      {"PatchTwoWheelsOfFour", "PATCH", "/api/v1/config", R"({"wheels":[{"max_accel_rad_s2":10},{"max_accel_rad_s2":10}]})", kJson, 400, "invalid_config", "/wheels"},
      {"PatchZeroWheelLimit", "PATCH", "/api/v1/config", FourWheelPatch(R"("max_wheel_speed_rad_s":0)"), kJson, 400, "invalid_config", "/wheels/0/max_wheel_speed_rad_s"},
      {"PatchGeometryIsStartOnly", "PATCH", "/api/v1/config", FourWheelPatch(R"("radius_m":0.06)"), kJson, 409, "start_only_field", "/wheels/0/radius_m"},
      {"PatchRateIsStartOnly", "PATCH", "/api/v1/config", R"({"loop":{"rate_hz":500}})", kJson, 409, "start_only_field", "/loop/rate_hz"},
      {"PatchServerIsStartOnly", "PATCH", "/api/v1/config", R"({"server":{"bind":"0.0.0.0"}})", kJson, 409, "start_only_field", "/server/bind"},
      {"PatchBackendIsStartOnly", "PATCH", "/api/v1/config", R"({"drive":{"sim":{"time_constant_s":0.1}}})", kJson, 409, "start_only_field", "/drive/sim/time_constant_s"},
      {"PatchBodyIsArray", "PATCH", "/api/v1/config", "[]", kJson, 400, "invalid_body", std::nullopt},
      {"PatchValidPartInvalidPart", "PATCH", "/api/v1/config", R"({"limits":{"watchdog_s":0.9,"stop_decel_rad_s2":-5}})", kJson, 400, "invalid_config", "/limits/stop_decel_rad_s2"},
      // Kinematics.
      {"InverseStringTheta", "POST", "/api/v1/kinematics/inverse", R"({"vx":1,"frame":"world","theta":"north"})", kJson, 400, "invalid_type", "theta"},
      {"ForwardWrongCount", "POST", "/api/v1/kinematics/forward", R"({"wheel_speeds_rad_s":[1,2]})", kJson, 400, "wrong_wheel_count", "wheel_speeds_rad_s"},
      {"MaxTwistZeroDirection", "POST", "/api/v1/limits/max-twist", R"({"vx":0,"vy":0,"wz":0})", kJson, 400, "zero_direction", std::nullopt},
      {"RegionNotANumber", "GET", "/api/v1/limits/region?wz=fast", "", "", 400, "invalid_type", "wz"},
      {"RegionInfinite", "GET", "/api/v1/limits/region?wz=inf", "", "", 400, "not_finite", "wz"},
      {"RegionUnknownParameter", "GET", "/api/v1/limits/region?vx=1", "", "", 400, "unknown_field", "vx"},
      // Paths and methods.
      {"UnknownPath", "GET", "/api/v1/teleport", "", "", 404, "not_found", std::nullopt},
      {"UnknownVersion", "POST", "/api/v2/cmd/twist", R"({"vx":0.1})", kJson, 404, "not_found", std::nullopt},
      {"GetOnPostRoute", "GET", "/api/v1/cmd/twist", "", "", 405, "method_not_allowed", std::nullopt},
      {"DeleteOnState", "DELETE", "/api/v1/state", "", "", 405, "method_not_allowed", std::nullopt},
      {"PutOnConfig", "PUT", "/api/v1/config", R"({"limits":{}})", kJson, 405, "method_not_allowed", std::nullopt},
      {"PostOnKinematics", "POST", "/api/v1/kinematics", "{}", kJson, 405, "method_not_allowed", std::nullopt},
  };
}

// What must not change: everything but the clocks and counters.
json Observable(httplib::Client& client) {
  json s = Get(client, "/api/v1/state").body;
  return {{"mode", s["mode"]},       {"reason", s["reason"]}, {"estop", s["estop"]},         {"command", s["command"]},
          {"pose", s["pose"]},       {"twist", s["twist"]},   {"saturation", s["saturation"]},
          {"rejected", s.value("rejected_commands", json(nullptr))},
          {"config", Get(client, "/api/v1/config").body}};
}

class MalformedRequest : public ::testing::TestWithParam<Malformed> {};

TEST_P(MalformedRequest, GetsTheRightErrorAndChangesNothing) {
  const Malformed& m = GetParam();
  httplib::Client client = SharedServer().Client();
  const json before = Observable(client);

  const auto r = Send(client, m.method, m.path, m.body, m.content_type);
  EXPECT_EQ(r.status, m.status) << r.raw;
  ASSERT_TRUE(r.body.is_object()) << "not JSON: " << r.raw;
  ASSERT_TRUE(r.body.contains("error")) << r.raw;
  const json& e = r.body["error"];
  EXPECT_EQ(e["code"], m.code) << r.raw;
  ASSERT_TRUE(e["message"].is_string());
  EXPECT_GT(e["message"].get<std::string>().size(), 10u);
  ASSERT_TRUE(e.contains("field"));
  if (m.field) {
    EXPECT_EQ(e["field"], *m.field) << r.raw;
  }

  // Give the loop a few cycles in case something slipped through.
  std::this_thread::sleep_for(20ms);
  EXPECT_EQ(Observable(client), before);
}

INSTANTIATE_TEST_SUITE_P(Catalogue, MalformedRequest, ::testing::ValuesIn(Catalogue()),
                         [](const ::testing::TestParamInfo<Malformed>& info) { return std::string(info.param.name); });

TEST(MalformedCatalogue, HasAtLeastThirtyCases) { EXPECT_GE(Catalogue().size(), 30u); }

TEST(MalformedRequest405, NamesTheAllowedMethods) {
  httplib::Client client = SharedServer().Client();
  const auto r = Send(client, "GET", "/api/v1/estop", "", "");
  EXPECT_EQ(r.status, 405);
  std::string allow;
  for (const auto& [k, v] : r.headers) {
    if (k == "Allow") allow = v;
  }
  EXPECT_NE(allow.find("POST"), std::string::npos);
  EXPECT_NE(allow.find("DELETE"), std::string::npos);
}

TEST(MalformedRequest, UnknownMethodIsAJsonError) {
  httplib::Client client = SharedServer().Client();
  const auto r = Send(client, "BREW", "/api/v1/state", "", "");
  EXPECT_EQ(r.status, 400) << r.raw;
  EXPECT_EQ(r.body["error"]["code"], "bad_request");
}

TEST(MalformedRequest, ServerSurvivesGarbageOnTheSocket) {
  // Bytes that are not HTTP, a request line without headers' end, a lying
  // Content-Length: each connection is answered or closed, and the server
  // keeps serving others (bounded timeouts, no crash).
  const int port = SharedServer().port();
  const std::string garbage = RawExchange(port, std::string("\x01\x02\xff\r\n\r\n", 7), 500ms);
  EXPECT_TRUE(garbage.empty() || garbage.rfind("HTTP/1.1 400", 0) == 0) << garbage;
  (void)RawExchange(port, "POST /api/v1/cmd/twist HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 1000\r\n\r\n{\"vx\":", 200ms);
  (void)RawExchange(port, "GET /api/v1/state HTTP/1.1\r\nHost: 127.0.0.1\r\n", 200ms);
  const std::string huge_uri = RawExchange(port, "GET /" + std::string(20000, 'a') + " HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n", 1000ms);
  EXPECT_TRUE(huge_uri.empty() || huge_uri.rfind("HTTP/1.1 4", 0) == 0) << huge_uri.substr(0, 200);
  httplib::Client client = SharedServer().Client();
  EXPECT_EQ(Get(client, "/healthz").status, 200);
  EXPECT_EQ(Get(client, "/api/v1/state").body["mode"], "idle");
}

}  // namespace
}  // namespace mecanumd::server_test
