// The catalogue of malformed requests: each gets the right status and error
// code in the one error shape, changes nothing (state and config are the
// same before and after), and the server serves the next request. The table
// is also docs/reliability.md's REST catalogue (DocsTableIsCurrent checks
// it; scripts/update-catalogue.sh regenerates it).

#include "tests/server/rest/shared_server.hpp"
#include "tests/server/support/doc_table.hpp"

#include <gtest/gtest.h>

#include <set>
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
  httplib::Headers headers{};  // sent besides Content-Type
  std::string raw{};           // non-empty: these bytes on a raw socket instead (method/path/body: for the docs)
  std::string kind{};          // the catalogue's class; set by Catalogue() from the section
};

// gtest prints the case by name instead of a hex dump.
void PrintTo(const Malformed& m, std::ostream* os) { *os << m.name << " (" << m.method << " " << m.path << ")"; }

std::string Deep(int depth) { return std::string(static_cast<std::size_t>(depth), '[') + std::string(static_cast<std::size_t>(depth), ']'); }

std::string FourWheelPatch(const std::string& wheel_fields) {
  std::string w = "{" + wheel_fields + "}";
  return R"({"wheels":[)" + w + "," + w + "," + w + "," + w + "]}";
}

const std::string kJson = "application/json";

// A request no HTTP client library would send: written on a raw socket.
Malformed Raw(const char* name, std::string method, std::string path, std::string head_and_body, int status, std::string code,
              std::string shown_body = "") {
  Malformed m{name, std::move(method), std::move(path), std::move(shown_body), "", status, std::move(code), std::nullopt};
  m.raw = std::move(head_and_body);
  return m;
}

std::string Head(const std::string& request_line, const std::string& headers = "") {
  return request_line + "\r\nHost: 127.0.0.1\r\nConnection: close\r\n" + headers + "\r\n";
}

std::string DeepObject(int depth) {
  std::string s;
  for (int i = 0; i < depth; ++i) s += "{\"a\":";
  s += "1";
  for (int i = 0; i < depth; ++i) s += "}";
  return s;
}

std::string NumberArray(int n) {
  std::string s = "[";
  for (int i = 0; i < n; ++i) s += i == 0 ? "1" : ",1";
  return s + "]";
}

struct Section {
  const char* kind;
  std::vector<Malformed> cases;
};

std::vector<Section> Sections() {
  return {
      {"syntax", {
      // Body syntax and shape.
      {"TwistInvalidJson", "POST", "/api/v1/cmd/twist", R"({"vx": )", kJson, 400, "invalid_json", std::nullopt},
      {"TwistTrailingGarbage", "POST", "/api/v1/cmd/twist", R"({"vx":0.1} x)", kJson, 400, "invalid_json", std::nullopt},
      {"TwistBodyIsArray", "POST", "/api/v1/cmd/twist", "[0.1, 0, 0]", kJson, 400, "invalid_body", std::nullopt},
      {"TwistBodyIsString", "POST", "/api/v1/cmd/twist", R"("forward")", kJson, 400, "invalid_body", std::nullopt},
      {"TwistEmptyBody", "POST", "/api/v1/cmd/twist", "", kJson, 400, "missing_body", std::nullopt},
      {"TwistNestedTooDeep", "POST", "/api/v1/cmd/twist", Deep(200), kJson, 400, "invalid_json", std::nullopt},
      {"TwistTruncatedObject", "POST", "/api/v1/cmd/twist", R"({"vx":0.1)", kJson, 400, "invalid_json", std::nullopt},
      {"TwistTruncatedKey", "POST", "/api/v1/cmd/twist", R"({"v)", kJson, 400, "invalid_json", std::nullopt},
      {"WheelsTruncatedArray", "POST", "/api/v1/cmd/wheels", R"({"wheel_speeds_rad_s":[1,1,)", kJson, 400, "invalid_json", std::nullopt},
      {"PatchTruncated", "PATCH", "/api/v1/config", R"({"limits":{"watchdog_s":0.3})", kJson, 400, "invalid_json", std::nullopt},
      {"TwistNaNLiteral", "POST", "/api/v1/cmd/twist", R"({"vx":NaN})", kJson, 400, "invalid_json", std::nullopt},
      {"TwistInfinityLiteral", "POST", "/api/v1/cmd/twist", R"({"vx":-Infinity})", kJson, 400, "invalid_json", std::nullopt},
      {"TwistSingleQuotes", "POST", "/api/v1/cmd/twist", "{'vx':0.1}", kJson, 400, "invalid_json", std::nullopt},
      {"TwistComment", "POST", "/api/v1/cmd/twist", R"({"vx":0.1 /* fast */})", kJson, 400, "invalid_json", std::nullopt},
      {"TwistDeepObjects", "POST", "/api/v1/cmd/twist", DeepObject(40), kJson, 400, "invalid_json", std::nullopt},
      {"PatchNestedTooDeep", "PATCH", "/api/v1/config", Deep(100), kJson, 400, "invalid_json", std::nullopt},
      {"WheelsNestedTooDeep", "POST", "/api/v1/cmd/wheels", R"({"wheel_speeds_rad_s":)" + Deep(50) + "}", kJson, 400, "invalid_json", std::nullopt},
      {"StopBodyIsNumber", "POST", "/api/v1/cmd/stop", "0", kJson, 400, "invalid_body", std::nullopt},
      {"OdometryBodyIsArray", "POST", "/api/v1/odometry/reset", "[0,0,0]", kJson, 400, "invalid_body", std::nullopt},
      {"InverseEmptyBody", "POST", "/api/v1/kinematics/inverse", "", kJson, 400, "missing_body", std::nullopt},
      }},
      {"utf8", {
      {"TwistInvalidUtf8Value", "POST", "/api/v1/cmd/twist", "{\"vx\":0.1,\"frame\":\"\xff\"}", kJson, 400, "invalid_json", std::nullopt},
      {"TwistInvalidUtf8Key", "POST", "/api/v1/cmd/twist", "{\"\xc3\x28\":1}", kJson, 400, "invalid_json", std::nullopt},
      {"TwistOverlongUtf8", "POST", "/api/v1/cmd/twist", "{\"frame\":\"\xc0\xaf\"}", kJson, 400, "invalid_json", std::nullopt},
      {"TwistLoneSurrogate", "POST", "/api/v1/cmd/twist", R"({"frame":"\ud800"})", kJson, 400, "invalid_json", std::nullopt},
      {"TwistNulInKey", "POST", "/api/v1/cmd/twist", R"({"v\u0000x":1})", kJson, 400, "unknown_field", std::string("v\0x", 3)},
      {"PatchInvalidUtf8", "PATCH", "/api/v1/config", "{\"description\":\"\xed\xa0\x80\"}", kJson, 400, "invalid_json", std::nullopt},
      }},
      {"types", {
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
      {"TwistObjectForNumber", "POST", "/api/v1/cmd/twist", R"({"vx":{"value":1}})", kJson, 400, "invalid_type", "vx"},
      {"TwistYawOutOfRange", "POST", "/api/v1/cmd/twist", R"({"wz":1e6})", kJson, 400, "out_of_range", "wz"},
      {"TwistVyMinusOverflow", "POST", "/api/v1/cmd/twist", R"({"vy":-1e309})", kJson, 400, "not_finite", "vy"},
      {"OdometryBoolY", "POST", "/api/v1/odometry/reset", R"({"y":false})", kJson, 400, "invalid_type", "y"},
      {"StopUnknownEmptyKey", "POST", "/api/v1/cmd/stop", R"({"":1})", kJson, 400, "unknown_field", ""},
      {"FaultsClearUnknownField", "POST", "/api/v1/faults/clear", R"({"all":true})", kJson, 400, "unknown_field", "all"},
      {"EStopClearUnknownField", "DELETE", "/api/v1/estop", R"({"force":true})", kJson, 400, "unknown_field", "force"},
      {"EStopClearTextBody", "DELETE", "/api/v1/estop", "clear", "text/plain", 400, "invalid_json", std::nullopt},
      {"MaxTwistUnknownField", "POST", "/api/v1/limits/max-twist", R"({"vx":1,"foo":1})", kJson, 400, "unknown_field", "foo"},
      }},
      {"media", {
      // Media type and size.
      {"TwistNoContentType", "POST", "/api/v1/cmd/twist", R"({"vx":0.1})", "", 415, "unsupported_media_type", std::nullopt},
      {"TwistTextPlain", "POST", "/api/v1/cmd/twist", R"({"vx":0.1})", "text/plain", 415, "unsupported_media_type", std::nullopt},
      {"TwistFormEncoded", "POST", "/api/v1/cmd/twist", "vx=0.1", "application/x-www-form-urlencoded", 415, "unsupported_media_type", std::nullopt},
      {"TwistBodyTooLarge", "POST", "/api/v1/cmd/twist", R"({"vx":0.1,"pad":")" + std::string(70000, 'a') + "\"}", kJson, 413, "payload_too_large", std::nullopt},
      {"TwistTextJson", "POST", "/api/v1/cmd/twist", R"({"vx":0.1})", "text/json", 415, "unsupported_media_type", std::nullopt},
      {"TwistJsonLookalike", "POST", "/api/v1/cmd/twist", R"({"vx":0.1})", "application/jsonx", 415, "unsupported_media_type", std::nullopt},
      {"TwistMultipart", "POST", "/api/v1/cmd/twist", R"({"vx":0.1})", "multipart/form-data; boundary=x", 415, "unsupported_media_type", std::nullopt},
      {"WheelsXml", "POST", "/api/v1/cmd/wheels", "<wheels/>", "application/xml", 415, "unsupported_media_type", std::nullopt},
      {"PatchBodyTooLarge", "PATCH", "/api/v1/config", R"({"description":")" + std::string(70000, 'd') + "\"}", kJson, 413, "payload_too_large", std::nullopt},
      Raw("ContentLengthOverLimit", "POST", "/api/v1/cmd/twist",
          Head("POST /api/v1/cmd/twist HTTP/1.1", "Content-Type: application/json\r\nContent-Length: 1000000\r\n"), 413, "payload_too_large"),
      Raw("ChunkedBody", "POST", "/api/v1/cmd/twist",
          Head("POST /api/v1/cmd/twist HTTP/1.1", "Content-Type: application/json\r\nTransfer-Encoding: chunked\r\n") + "a\r\n{\"vx\":0.1}\r\n0\r\n\r\n",
          411, "length_required", R"({"vx":0.1} (chunked))"),
      Raw("ContentLengthNotANumber", "POST", "/api/v1/cmd/twist",
          Head("POST /api/v1/cmd/twist HTTP/1.1", "Content-Type: application/json\r\nContent-Length: ten\r\n"), 400, "bad_request"),
      Raw("TwoContentLengths", "POST", "/api/v1/cmd/twist",
          Head("POST /api/v1/cmd/twist HTTP/1.1", "Content-Type: application/json\r\nContent-Length: 10\r\nContent-Length: 2\r\n") + R"({"vx":0.1})",
          400, "bad_request", R"({"vx":0.1})"),
      Raw("BareLfLineEnds", "GET", "/api/v1/state", "GET /api/v1/state HTTP/1.1\nHost: 127.0.0.1\nConnection: close\n\n", 400, "bad_request"),
      Raw("UriTooLong", "GET", "/api/v1/state?pad=(9000 bytes)", Head("GET /api/v1/state?pad=" + std::string(9000, 'p') + " HTTP/1.1"), 414, "uri_too_long"),
      Raw("HeaderLineTooLong", "GET", "/api/v1/state", Head("GET /api/v1/state HTTP/1.1", "X-Pad: " + std::string(9000, 'h') + "\r\n"), 431,
          "header_too_large"),
      Raw("HeadTooLarge", "GET", "/api/v1/state",
          Head("GET /api/v1/state HTTP/1.1", "X-Pad-1: " + std::string(6000, 'h') + "\r\nX-Pad-2: " + std::string(6000, 'h') +
                                                 "\r\nX-Pad-3: " + std::string(6000, 'h') + "\r\n"),
          431, "header_too_large"),
      Raw("NotHttp", "GET", "/", "HELLO ROBOT\r\n\r\n", 400, "bad_request", "HELLO ROBOT"),
      }},
      {"wheels", {
      // Wheels.
      {"WheelsTooFew", "POST", "/api/v1/cmd/wheels", R"({"wheel_speeds_rad_s":[1,1,1]})", kJson, 400, "wrong_wheel_count", "wheel_speeds_rad_s"},
      {"WheelsTooMany", "POST", "/api/v1/cmd/wheels", R"({"wheel_speeds_rad_s":[1,1,1,1,1]})", kJson, 400, "wrong_wheel_count", "wheel_speeds_rad_s"},
      {"WheelsStringEntry", "POST", "/api/v1/cmd/wheels", R"({"wheel_speeds_rad_s":[1,1,"2",1]})", kJson, 400, "invalid_type", "wheel_speeds_rad_s/2"},
      {"WheelsOverflowEntry", "POST", "/api/v1/cmd/wheels", R"({"wheel_speeds_rad_s":[1,1,1,1e999]})", kJson, 400, "not_finite", std::nullopt},
      {"WheelsNotArray", "POST", "/api/v1/cmd/wheels", R"({"wheel_speeds_rad_s":5})", kJson, 400, "invalid_type", "wheel_speeds_rad_s"},
      {"WheelsMissingField", "POST", "/api/v1/cmd/wheels", "{}", kJson, 400, "missing_field", "wheel_speeds_rad_s"},
      {"WheelsMisspelledField", "POST", "/api/v1/cmd/wheels", R"({"wheel_speed_rad_s":[1,1,1,1]})", kJson, 400, "missing_field", "wheel_speeds_rad_s"},
      {"WheelsEmpty", "POST", "/api/v1/cmd/wheels", R"({"wheel_speeds_rad_s":[]})", kJson, 400, "wrong_wheel_count", "wheel_speeds_rad_s"},
      {"WheelsHugeArray", "POST", "/api/v1/cmd/wheels", R"({"wheel_speeds_rad_s":)" + NumberArray(10000) + "}", kJson, 400, "wrong_wheel_count", "wheel_speeds_rad_s"},
      {"WheelsNullArray", "POST", "/api/v1/cmd/wheels", R"({"wheel_speeds_rad_s":null})", kJson, 400, "invalid_type", "wheel_speeds_rad_s"},
      {"WheelsObjectEntry", "POST", "/api/v1/cmd/wheels", R"({"wheel_speeds_rad_s":[1,{},1,1]})", kJson, 400, "invalid_type", "wheel_speeds_rad_s/1"},
      {"WheelsNestedEntry", "POST", "/api/v1/cmd/wheels", R"({"wheel_speeds_rad_s":[[1],1,1,1]})", kJson, 400, "invalid_type", "wheel_speeds_rad_s/0"},
      {"WheelsEntryOutOfRange", "POST", "/api/v1/cmd/wheels", R"({"wheel_speeds_rad_s":[1,1,1,1e9]})", kJson, 400, "out_of_range", "wheel_speeds_rad_s/3"},
      {"WheelsUnknownField", "POST", "/api/v1/cmd/wheels", R"({"wheel_speeds_rad_s":[1,1,1,1],"ramp":false})", kJson, 400, "unknown_field", "ramp"},
      {"ForwardHugeArray", "POST", "/api/v1/kinematics/forward", R"({"wheel_speeds_rad_s":)" + NumberArray(5000) + "}", kJson, 400, "wrong_wheel_count", "wheel_speeds_rad_s"},
      {"ForwardOverflowEntry", "POST", "/api/v1/kinematics/forward", R"({"wheel_speeds_rad_s":[1,1,1,1e400]})", kJson, 400, "not_finite", std::nullopt},
      }},
      {"commands", {
      // Commands with optional bodies.
      {"StopUnknownField", "POST", "/api/v1/cmd/stop", R"({"now":true})", kJson, 400, "unknown_field", "now"},
      {"EStopTextBody", "POST", "/api/v1/estop", "stop!", "text/plain", 415, "unsupported_media_type", std::nullopt},
      {"EStopBodyNotObject", "POST", "/api/v1/estop", "[]", kJson, 400, "invalid_body", std::nullopt},
      {"OdometryStringX", "POST", "/api/v1/odometry/reset", R"({"x":"1"})", kJson, 400, "invalid_type", "x"},
      {"OdometryOverflowTheta", "POST", "/api/v1/odometry/reset", R"({"theta":1e400})", kJson, 400, "not_finite", "theta"},
      {"OdometryUnknownField", "POST", "/api/v1/odometry/reset", R"({"x":1,"heading":0})", kJson, 400, "unknown_field", "heading"},
      }},
      {"patch", {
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
      {"PatchZeroWatchdog", "PATCH", "/api/v1/config", R"({"limits":{"watchdog_s":0}})", kJson, 400, "invalid_config", "/limits/watchdog_s"},
      {"PatchZeroStopDecel", "PATCH", "/api/v1/config", R"({"limits":{"stop_decel_rad_s2":0}})", kJson, 400, "invalid_config", "/limits/stop_decel_rad_s2"},
      {"PatchOverflowWatchdog", "PATCH", "/api/v1/config", R"({"limits":{"watchdog_s":1e400}})", kJson, 400, "not_finite", "watchdog_s"},
      {"PatchNegativeWheelAccel", "PATCH", "/api/v1/config", FourWheelPatch(R"("max_accel_rad_s2":-10)"), kJson, 400, "invalid_config", "/wheels/0/max_accel_rad_s2"},
      {"PatchZeroWheelAccel", "PATCH", "/api/v1/config", FourWheelPatch(R"("max_accel_rad_s2":0)"), kJson, 400, "invalid_config", "/wheels/0/max_accel_rad_s2"},
      {"PatchNegativeWheelSpeed", "PATCH", "/api/v1/config", FourWheelPatch(R"("max_wheel_speed_rad_s":-1)"), kJson, 400, "invalid_config", "/wheels/0/max_wheel_speed_rad_s"},
      {"PatchHugeWheelSpeed", "PATCH", "/api/v1/config", FourWheelPatch(R"("max_wheel_speed_rad_s":1e6)"), kJson, 400, "invalid_config", "/wheels/0/max_wheel_speed_rad_s"},
      {"PatchNoWheels", "PATCH", "/api/v1/config", R"({"wheels":[]})", kJson, 400, "invalid_config", "/wheels"},
      {"PatchFiveWheels", "PATCH", "/api/v1/config", R"({"wheels":[{},{},{},{},{}]})", kJson, 400, "invalid_config", "/wheels"},
      {"PatchWheelsNotArray", "PATCH", "/api/v1/config", R"({"wheels":{"0":{}}})", kJson, 400, "invalid_config", "/wheels"},
      {"PatchLimitsNotObject", "PATCH", "/api/v1/config", R"({"limits":5})", kJson, 400, "invalid_config", "/limits"},
      }},
      {"kinematics", {
      // Kinematics.
      {"InverseStringTheta", "POST", "/api/v1/kinematics/inverse", R"({"vx":1,"frame":"world","theta":"north"})", kJson, 400, "invalid_type", "theta"},
      {"ForwardWrongCount", "POST", "/api/v1/kinematics/forward", R"({"wheel_speeds_rad_s":[1,2]})", kJson, 400, "wrong_wheel_count", "wheel_speeds_rad_s"},
      {"MaxTwistZeroDirection", "POST", "/api/v1/limits/max-twist", R"({"vx":0,"vy":0,"wz":0})", kJson, 400, "zero_direction", std::nullopt},
      {"RegionNotANumber", "GET", "/api/v1/limits/region?wz=fast", "", "", 400, "invalid_type", "wz"},
      {"RegionInfinite", "GET", "/api/v1/limits/region?wz=inf", "", "", 400, "not_finite", "wz"},
      {"RegionUnknownParameter", "GET", "/api/v1/limits/region?vx=1", "", "", 400, "unknown_field", "vx"},
      {"InverseMissingTheta", "POST", "/api/v1/kinematics/inverse", R"({"vx":1,"frame":"world","theta":null})", kJson, 400, "invalid_type", "theta"},
      }},
      {"query", {
      {"RegionEmptyValue", "GET", "/api/v1/limits/region?wz=", "", "", 400, "invalid_type", "wz"},
      {"RegionNaN", "GET", "/api/v1/limits/region?wz=nan", "", "", 400, "not_finite", "wz"},
      {"RegionOverflow", "GET", "/api/v1/limits/region?wz=1e400", "", "", 400, "invalid_type", "wz"},
      {"RegionHex", "GET", "/api/v1/limits/region?wz=0x10", "", "", 400, "invalid_type", "wz"},
      {"RegionOutOfRange", "GET", "/api/v1/limits/region?wz=1e9", "", "", 400, "out_of_range", "wz"},
      {"RegionDuplicate", "GET", "/api/v1/limits/region?wz=1&wz=2", "", "", 400, "duplicate_field", "wz"},
      {"RegionSemicolonSeparator", "GET", "/api/v1/limits/region?wz=1;vx=2", "", "", 400, "invalid_type", "wz"},
      {"RegionExtraEquals", "GET", "/api/v1/limits/region?wz=1=2", "", "", 400, "invalid_type", "wz"},
      {"RegionBadPercent", "GET", "/api/v1/limits/region?wz=%zz", "", "", 400, "invalid_query", std::nullopt},
      {"RegionTruncatedPercent", "GET", "/api/v1/limits/region?wz=1%2", "", "", 400, "invalid_query", std::nullopt},
      {"RegionNulByte", "GET", "/api/v1/limits/region?wz=1%00", "", "", 400, "invalid_type", "wz"},
      {"RegionInvalidUtf8Name", "GET", "/api/v1/limits/region?%ff=1", "", "", 400, "unknown_field", std::nullopt},
      {"RegionNameWithoutValue", "GET", "/api/v1/limits/region?wz", "", "", 400, "invalid_type", "wz"},
      }},
      {"paths", {
      // Paths and methods.
      {"UnknownPath", "GET", "/api/v1/teleport", "", "", 404, "not_found", std::nullopt},
      {"UnknownVersion", "POST", "/api/v2/cmd/twist", R"({"vx":0.1})", kJson, 404, "not_found", std::nullopt},
      {"GetOnPostRoute", "GET", "/api/v1/cmd/twist", "", "", 405, "method_not_allowed", std::nullopt},
      {"DeleteOnState", "DELETE", "/api/v1/state", "", "", 405, "method_not_allowed", std::nullopt},
      {"PutOnConfig", "PUT", "/api/v1/config", R"({"limits":{}})", kJson, 405, "method_not_allowed", std::nullopt},
      {"PostOnKinematics", "POST", "/api/v1/kinematics", "{}", kJson, 405, "method_not_allowed", std::nullopt},
      {"PatchOnTwist", "PATCH", "/api/v1/cmd/twist", "{}", kJson, 405, "method_not_allowed", std::nullopt},
      {"DeleteOnWheels", "DELETE", "/api/v1/cmd/wheels", "", "", 405, "method_not_allowed", std::nullopt},
      {"PostOnState", "POST", "/api/v1/state", "{}", kJson, 405, "method_not_allowed", std::nullopt},
      {"PostOnConfig", "POST", "/api/v1/config", "{}", kJson, 405, "method_not_allowed", std::nullopt},
      {"PutOnEStop", "PUT", "/api/v1/estop", "{}", kJson, 405, "method_not_allowed", std::nullopt},
      {"GetOnFaultsClear", "GET", "/api/v1/faults/clear", "", "", 405, "method_not_allowed", std::nullopt},
      {"PostOnHealthz", "POST", "/healthz", "", "", 405, "method_not_allowed", std::nullopt},
      {"TrailingSlash", "GET", "/api/v1/state/", "", "", 404, "not_found", std::nullopt},
      {"UpperCasePath", "GET", "/API/V1/STATE", "", "", 404, "not_found", std::nullopt},
      {"DoubleSlash", "GET", "/api//v1/state", "", "", 404, "not_found", std::nullopt},
      {"PartialPath", "GET", "/api/v1/cmd", "", "", 404, "not_found", std::nullopt},
      {"PostToUnknownPath", "POST", "/api/v1/cmd/teleport", R"({"x":1})", kJson, 404, "not_found", std::nullopt},
      Raw("PathTraversal", "GET", "/api/v1/../../../etc/passwd", Head("GET /api/v1/../../../etc/passwd HTTP/1.1"), 404, "not_found"),
      }},
  };
}

std::vector<Malformed> Catalogue() {
  std::vector<Malformed> all;
  for (Section& s : Sections()) {
    for (Malformed& m : s.cases) {
      m.kind = s.kind;
      all.push_back(std::move(m));
    }
  }
  return all;
}

class MalformedRequest : public ::testing::TestWithParam<Malformed> {};

// The reply to raw bytes: the status line's code and the body after the head.
JsonReply ParseRawReply(const std::string& reply) {
  JsonReply r;
  r.raw = reply;
  if (reply.rfind("HTTP/1.", 0) != 0 || reply.size() < 12) return r;
  r.status = std::atoi(reply.c_str() + 9);
  const std::size_t body = reply.find("\r\n\r\n");
  if (body != std::string::npos) r.body = json::parse(reply.substr(body + 4), nullptr, /*allow_exceptions=*/false);
  return r;
}

TEST_P(MalformedRequest, GetsTheRightErrorAndChangesNothing) {
  const Malformed& m = GetParam();
  httplib::Client client = SharedServer().Client();
  const json before = ObservableState(client);

  const JsonReply r = m.raw.empty() ? Send(client, m.method, m.path, m.body, m.content_type, m.headers)
                                    : ParseRawReply(RawExchange(SharedServer().port(), m.raw, 2000ms));
  EXPECT_EQ(r.status, m.status) << r.raw.substr(0, 400);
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
  EXPECT_EQ(ObservableState(client), before);
  // And the server still serves.
  EXPECT_EQ(Get(client, "/healthz").status, 200);
}

INSTANTIATE_TEST_SUITE_P(Catalogue, MalformedRequest, ::testing::ValuesIn(Catalogue()),
                         [](const ::testing::TestParamInfo<Malformed>& info) { return std::string(info.param.name); });

TEST(MalformedCatalogue, HasAtLeastEightyCasesWithUniqueNames) {
  const auto all = Catalogue();
  EXPECT_GE(all.size(), 80u);
  std::set<std::string> names;
  for (const Malformed& m : all) EXPECT_TRUE(names.insert(m.name).second) << m.name;
}

// The catalogue as docs/reliability.md shows it.
std::string CatalogueMarkdown() {
  std::string out = "| # | Class | Case | Request | Content-Type | Answer | Error code | Field |\n|---|---|---|---|---|---|---|---|\n";
  int n = 0;
  for (const Malformed& m : Catalogue()) {
    const std::string request = m.method + " " + m.path;
    std::string body = m.body;
    if (!m.raw.empty() && body.empty()) body = "(raw: " + m.raw.substr(0, m.raw.find("\r\n")) + ", ...)";
    out += "| " + std::to_string(++n) + " | " + m.kind + " | " + m.name + " | " + CodeCell(request, 50) + (body.empty() ? "" : " " + CodeCell(body, 50)) +
           " | " + CodeCell(m.content_type, 40) + " | " + std::to_string(m.status) + " | `" + m.code + "` | " +
           (m.field ? (m.field->empty() ? "`\"\"`" : CodeCell(*m.field, 40)) : "") + " |\n";
  }
  return out;
}

TEST(MalformedCatalogue, DocsTableIsCurrent) {
  CheckGeneratedDocTable(SourceDir(), "docs/reliability.md", "rest-catalogue", CatalogueMarkdown());
}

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
