#include "server/request_json.hpp"

#include <cmath>
#include <sstream>

namespace mecanumd::server {

using nlohmann::json;

std::string TypeName(const json& v) {
  if (v.is_number()) return "a number";
  if (v.is_string()) return "a string";
  if (v.is_boolean()) return "a boolean";
  if (v.is_null()) return "null";
  if (v.is_array()) return "an array";
  return "an object";
}

std::string FormatNumber(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

namespace {

// Bodies are small flat objects; a deeper document is refused before anything
// recursive (dump, compare) can touch it.
constexpr int kMaxBodyDepth = 32;


// A number as JSON would carry it, with infinities and NaN spelled out
// (nlohmann dumps them as null, which would read as "got null").
std::string QuoteNumber(const json& v) {
  const double d = v.get<double>();
  if (std::isnan(d)) return "NaN";
  if (std::isinf(d)) return d > 0 ? "Infinity (the number overflows a double)" : "-Infinity (the number overflows a double)";
  return Quote(v);
}

double ReadFiniteNumber(const json& v, const std::string& field, double max_abs) {
  if (!v.is_number()) {
    throw RequestError(MakeError(400, "invalid_type", "Field \"" + field + "\" must be a number, got " + TypeName(v) + " " + Quote(v) + ".", field));
  }
  const double d = v.get<double>();
  if (!std::isfinite(d)) {
    throw RequestError(MakeError(400, "not_finite", "Field \"" + field + "\" must be a finite number, got " + QuoteNumber(v) + ".", field));
  }
  if (std::abs(d) > max_abs) {
    throw RequestError(MakeError(400, "out_of_range",
                                 "Field \"" + field + "\" must be between -" + FormatNumber(max_abs) + " and " + FormatNumber(max_abs) +
                                     ", got " + Quote(v) + ".",
                                 field));
  }
  return d;
}

}  // namespace

ApiError MakeError(int status, std::string code, std::string message, std::optional<std::string> field) {
  ApiError e;
  e.status = status;
  e.code = std::move(code);
  e.message = std::move(message);
  e.field = std::move(field);
  return e;
}

std::string Quote(const json& value) {
  std::string s = value.dump(-1, ' ', false, json::error_handler_t::replace);
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

FieldReader::FieldReader(const json& body, bool body_optional) : body_(body) {
  if (body_.is_null() && body_optional) return;
  if (body_.is_null()) {
    throw RequestError(MakeError(400, "missing_body", "This endpoint needs a JSON object body (Content-Type: application/json)."));
  }
  if (!body_.is_object()) {
    throw RequestError(MakeError(400, "invalid_body", "The body must be a JSON object, got " + TypeName(body_) + " " + Quote(body_) + "."));
  }
}

bool FieldReader::Has(std::string_view key) const { return body_.is_object() && body_.contains(key); }

const json& FieldReader::Raw(std::string_view key) {
  seen_.emplace(key);
  return body_.at(std::string(key));
}

double FieldReader::Number(std::string_view key, double fallback, double max_abs) {
  if (!Has(key)) return fallback;
  return ReadFiniteNumber(Raw(key), std::string(key), max_abs);
}

bool FieldReader::Flag(std::string_view key, bool fallback) {
  if (!Has(key)) return fallback;
  const json& v = Raw(key);
  if (!v.is_boolean()) {
    const std::string field(key);
    throw RequestError(MakeError(400, "invalid_type", "Field \"" + field + "\" must be true or false, got " + TypeName(v) + " " + Quote(v) + ".", field));
  }
  return v.get<bool>();
}

std::string FieldReader::Choice(std::string_view key, std::string_view fallback, std::initializer_list<std::string_view> allowed) {
  if (!Has(key)) return std::string(fallback);
  const json& v = Raw(key);
  std::string list;
  for (std::string_view a : allowed) list += (list.empty() ? "\"" : ", \"") + std::string(a) + "\"";
  const std::string field(key);
  if (!v.is_string()) {
    throw RequestError(MakeError(400, "invalid_type", "Field \"" + field + "\" must be one of " + list + ", got " + TypeName(v) + " " + Quote(v) + ".", field));
  }
  const auto& s = v.get_ref<const std::string&>();
  for (std::string_view a : allowed) {
    if (s == a) return s;
  }
  throw RequestError(MakeError(400, "invalid_value", "Field \"" + field + "\" must be one of " + list + ", got " + Quote(v) + ".", field));
}

WheelVector FieldReader::Numbers(std::string_view key, std::size_t count, double max_abs) {
  const std::string field(key);
  if (!Has(key)) {
    throw RequestError(MakeError(400, "missing_field", "Field \"" + field + "\" is required: an array of " + std::to_string(count) + " numbers.", field));
  }
  const json& v = Raw(key);
  if (!v.is_array()) {
    throw RequestError(MakeError(400, "invalid_type", "Field \"" + field + "\" must be an array of numbers, got " + TypeName(v) + " " + Quote(v) + ".", field));
  }
  if (v.size() != count) {
    throw RequestError(MakeError(400, "wrong_wheel_count",
                                 "Field \"" + field + "\" must list one speed per wheel: " + std::to_string(count) + " numbers, got " +
                                     std::to_string(v.size()) + ".",
                                 field));
  }
  WheelVector out(static_cast<Eigen::Index>(count));
  for (std::size_t i = 0; i < count; ++i) {
    out[static_cast<Eigen::Index>(i)] = ReadFiniteNumber(v[i], field + "/" + std::to_string(i), max_abs);
  }
  return out;
}

void FieldReader::Finish() const {
  if (!body_.is_object()) return;
  for (const auto& [k, v] : body_.items()) {
    if (!seen_.count(k)) {
      throw RequestError(MakeError(400, "unknown_field", "Field \"" + k + "\" is not part of this request.", k));
    }
  }
}

TwistRequest ReadTwist(FieldReader& reader) {
  TwistRequest t;
  t.vx = reader.Number("vx", 0.0, kMaxLinearSpeedRequest_m_s);
  t.vy = reader.Number("vy", 0.0, kMaxLinearSpeedRequest_m_s);
  t.wz = reader.Number("wz", 0.0, kMaxYawRateRequest_rad_s);
  t.world = reader.Choice("frame", "body", {"body", "world"}) == "world";
  return t;
}

void RequireObject(const json& body) { FieldReader reader(body); }

void RequireNoFields(const json& body) { FieldReader(body, /*body_optional=*/true).Finish(); }

json ParseBody(std::string_view text) {
  if (text.empty()) return nullptr;
  std::string last_key;  // for naming the field of a number that overflows
  const json::parser_callback_t limit_depth = [&last_key](int depth, json::parse_event_t event, json& parsed) {
    if (depth > kMaxBodyDepth) {
      throw RequestError(MakeError(400, "invalid_json", "The body nests deeper than " + std::to_string(kMaxBodyDepth) + " levels."));
    }
    if (event == json::parse_event_t::key && parsed.is_string()) last_key = parsed.get<std::string>();
    return true;
  };
  try {
    return json::parse(text.begin(), text.end(), limit_depth);
  } catch (const json::parse_error& e) {
    // e.what() is "[json.exception.parse_error.101] parse error at line 1, column 5: ..."
    std::string detail = e.what();
    const auto pos = detail.find("] ");
    if (pos != std::string::npos) detail = detail.substr(pos + 2);
    throw RequestError(MakeError(400, "invalid_json", "The body is not valid JSON: " + detail + "."));
  } catch (const json::out_of_range&) {
    // nlohmann refuses numbers beyond a double's range (1e400) while parsing.
    std::optional<std::string> field;
    if (!last_key.empty()) field = last_key;
    throw RequestError(MakeError(400, "not_finite",
                                 "The body holds a number too large for a double" +
                                     (field ? " in field \"" + *field + "\"" : std::string()) + "; numbers must be finite.",
                                 field));
  }
}

}  // namespace mecanumd::server
