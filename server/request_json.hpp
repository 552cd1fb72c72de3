#pragma once
// Strict reading of request bodies, shared by REST and the WebSocket: every
// number finite and in range, every field known, every type exact. A failed
// read throws RequestError carrying the ApiError to answer; the edge (the
// CommandService, an HTTP route, the WebSocket dispatch) catches it once.

#include "core/kinematics/types.hpp"
#include "server/api_error.hpp"

#include <nlohmann/json.hpp>

#include <initializer_list>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>

namespace mecanumd::server {

/// A request that cannot be accepted; `error` is the reply.
class RequestError : public std::runtime_error {
 public:
  explicit RequestError(ApiError error) : std::runtime_error(error.message), error_(std::move(error)) {}
  [[nodiscard]] const ApiError& error() const { return error_; }

 private:
  ApiError error_;
};

/// Builds an ApiError (the one place codes and statuses are paired with messages).
[[nodiscard]] ApiError MakeError(int status, std::string code, std::string message,
                                 std::optional<std::string> field = std::nullopt);

/// `value` as the short JSON text quoted in messages ("got ..."), cut at 40 characters.
[[nodiscard]] std::string Quote(const nlohmann::json& value);
/// "a number", "a string", ... for messages ("must be a number, got a string").
[[nodiscard]] std::string TypeName(const nlohmann::json& value);
/// A limit as a person reads it (shortest form, no trailing zeros).
[[nodiscard]] std::string FormatNumber(double value);

/// Largest magnitudes a request may give: beyond them the maths would
/// overflow long before any robot could follow. Bigger finite values are 400 out_of_range.
inline constexpr double kMaxLinearSpeedRequest_m_s = 1000.0;
inline constexpr double kMaxYawRateRequest_rad_s = 1000.0;
inline constexpr double kMaxWheelSpeedRequest_rad_s = 1.0e6;
inline constexpr double kMaxPositionRequest_m = 1.0e6;

/// Reads the fields of one JSON object. A null body reads as an empty object
/// when `body_optional` is true (endpoints whose body may be left out).
class FieldReader {
 public:
  explicit FieldReader(const nlohmann::json& body, bool body_optional = false);

  [[nodiscard]] bool Has(std::string_view key) const;
  /// A finite number with |value| <= max_abs; `fallback` when absent.
  [[nodiscard]] double Number(std::string_view key, double fallback, double max_abs);
  /// A JSON boolean; `fallback` when absent.
  [[nodiscard]] bool Flag(std::string_view key, bool fallback);
  /// One of `allowed`; `fallback` when absent.
  [[nodiscard]] std::string Choice(std::string_view key, std::string_view fallback,
                                   std::initializer_list<std::string_view> allowed);
  /// An array of exactly `count` finite numbers with |u_i| <= max_abs (required).
  [[nodiscard]] WheelVector Numbers(std::string_view key, std::size_t count, double max_abs);
  /// Refuses every field not read so far (400 unknown_field). Call last.
  void Finish() const;

 private:
  const nlohmann::json& Raw(std::string_view key);
  const nlohmann::json& body_;
  std::set<std::string, std::less<>> seen_;
};

/// A twist request {"vx","vy","wz"} (missing components 0) plus "frame".
struct TwistRequest {
  double vx{0.0};
  double vy{0.0};
  double wz{0.0};
  bool world{false};  ///< "frame":"world"
};

/// Reads vx, vy, wz and frame from `reader` (does not call Finish).
[[nodiscard]] TwistRequest ReadTwist(FieldReader& reader);

/// Throws 400 missing_body for null and 400 invalid_body for anything but an object.
void RequireObject(const nlohmann::json& body);
/// For endpoints whose body is optional and has no fields: null or {} only.
void RequireNoFields(const nlohmann::json& body);

/// Parses a request body. Empty text gives null; invalid JSON throws
/// RequestError 400 invalid_json with the parser's position.
[[nodiscard]] nlohmann::json ParseBody(std::string_view text);

}  // namespace mecanumd::server
