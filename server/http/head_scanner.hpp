#pragma once
// Finds where one HTTP/1.1 request ends in the bytes a connection sent so far,
// with hard limits, before any of it is handed to cpp-httplib: the accept
// front (http_front.cpp) buffers a request only once this says how long it
// is. Debian's cpp-httplib 0.11.4 would itself buffer unbounded header lines
// (CVE-2025-53628) and whole chunked bodies (CVE-2025-46728), so here a
// request is framed by Content-Length only, and every limit is checked as
// the bytes arrive, never after buffering them. Pure code: no I/O.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace mecanumd::server {

struct HeadLimits {
  std::size_t max_line_bytes{8192};   ///< one line of the head, CRLF included (cpp-httplib's own cap is 8192 too)
  std::size_t max_head_bytes{16384};  ///< request line + header lines + the blank line
  std::size_t max_body_bytes{65536};  ///< Content-Length above this is refused unread
};

enum class HeadVerdict {
  kIncomplete,       ///< no blank line yet and no limit broken: read more
  kComplete,         ///< head() describes the request; body_bytes follow the head
  kUriTooLong,       ///< 414: the request line is longer than max_line_bytes
  kHeaderTooLarge,   ///< 431: a header line, or the whole head, is over its limit
  kBadRequest,       ///< 400: framing the front cannot trust (bare LF, folded line, bad Content-Length, ...)
  kLengthRequired,   ///< 411: Transfer-Encoding (chunked or any other): a body must have a Content-Length
  kPayloadTooLarge,  ///< 413: Content-Length over max_body_bytes
};

/// What the front needs to know about a complete head.
struct RequestHead {
  std::size_t head_bytes{0};      ///< from the start of the buffer to the end of the blank line (leading blank lines included)
  std::size_t body_bytes{0};      ///< Content-Length (0 without one)
  std::string method;
  std::string path;               ///< the target without its query
  bool http10{false};             ///< HTTP/1.0: no 100 Continue
  bool expect_continue{false};    ///< Expect: 100-continue
  bool urgent{false};             ///< POST /api/v1/estop or POST /api/v1/cmd/stop: served before other requests
  [[nodiscard]] std::size_t total_bytes() const { return head_bytes + body_bytes; }
};

/// Debian's cpp-httplib is built with Brotli and picks it whenever a client
/// offers "br" (every browser does), at quality 11: 1.2 to 2 s for a 100 kB
/// plan preview on the robot's computer, against 40 ms for gzip. Rewrites the
/// request's Accept-Encoding headers in place to offer gzip only (or
/// identity), so httplib answers with gzip. `head_bytes`: the head's length.
/// Returns whether it changed anything.
bool OfferGzipOnly(std::string& request, std::size_t head_bytes);

/// Incremental: call Scan with the connection's buffer each time bytes are
/// appended to it; only the new bytes are examined. Reset after the request
/// has been taken out of the buffer (the buffer then starts with the next one).
class HeadScanner {
 public:
  explicit HeadScanner(HeadLimits limits = {}) : limits_(limits) {}

  /// `buffer` starts at this request and only grew since the last call.
  HeadVerdict Scan(std::string_view buffer);
  /// Valid after kComplete.
  [[nodiscard]] const RequestHead& head() const { return head_; }
  /// After an error verdict: a sentence naming the rule and the value (for the JSON error).
  [[nodiscard]] const std::string& error() const { return error_; }
  [[nodiscard]] const HeadLimits& limits() const { return limits_; }
  void Reset();

 private:
  HeadVerdict Fail(HeadVerdict verdict, std::string message);
  HeadVerdict LineTooLong(std::string_view buffer);
  HeadVerdict HeadTooLarge();
  HeadVerdict RequestLine(std::string_view line);
  HeadVerdict HeaderLine(std::string_view line);
  HeadVerdict Finish(std::size_t head_end);

  HeadLimits limits_;
  std::size_t scanned_{0};     // bytes of the buffer already searched for '\n'
  std::size_t line_start_{0};  // where the line being read begins
  bool have_request_line_{false};
  bool transfer_encoding_{false};
  bool content_length_seen_{false};
  std::uint64_t content_length_{0};
  HeadVerdict done_{HeadVerdict::kIncomplete};  // sticky once decided
  RequestHead head_;
  std::string error_;
};

}  // namespace mecanumd::server
