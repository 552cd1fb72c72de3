#include "server/http/head_scanner.hpp"

#include <algorithm>
#include <cctype>
#include <cstring>

namespace mecanumd::server {

namespace {

bool IEquals(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           const auto lower = [](char c) { return c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c; };
           return lower(x) == lower(y);
         });
}

bool IsOws(char c) { return c == ' ' || c == '\t'; }

std::string_view TrimOws(std::string_view s) {
  while (!s.empty() && IsOws(s.front())) s.remove_prefix(1);
  while (!s.empty() && IsOws(s.back())) s.remove_suffix(1);
  return s;
}

// A value quoted in an error message: printable ASCII only, at most 40 characters.
std::string Printable(std::string_view s) {
  std::string out = "\"";
  for (char c : s.substr(0, 40)) out += (c >= 0x20 && c < 0x7f && c != '"') ? c : '?';
  if (s.size() > 40) out += "...";
  return out + "\"";
}

}  // namespace

void HeadScanner::Reset() {
  const HeadLimits limits = limits_;
  *this = HeadScanner(limits);
}

HeadVerdict HeadScanner::Fail(HeadVerdict verdict, std::string message) {
  done_ = verdict;
  error_ = std::move(message);
  return verdict;
}

HeadVerdict HeadScanner::LineTooLong(std::string_view buffer) {
  if (!have_request_line_) {
    return Fail(HeadVerdict::kUriTooLong, "The request line is longer than " + std::to_string(limits_.max_line_bytes) + " bytes.");
  }
  const std::string_view start = buffer.substr(line_start_, 64);
  const std::size_t colon = start.find(':');
  return Fail(HeadVerdict::kHeaderTooLarge,
              "A header line" + (colon != std::string_view::npos ? " (" + Printable(start.substr(0, colon)) + ")" : std::string()) +
                  " is longer than " + std::to_string(limits_.max_line_bytes) + " bytes.");
}

HeadVerdict HeadScanner::HeadTooLarge() {
  return Fail(HeadVerdict::kHeaderTooLarge,
              "The request head (request line and headers) is larger than " + std::to_string(limits_.max_head_bytes) + " bytes.");
}

HeadVerdict HeadScanner::Scan(std::string_view buffer) {
  if (done_ != HeadVerdict::kIncomplete) return done_;
  while (scanned_ < buffer.size()) {
    const void* nl = std::memchr(buffer.data() + scanned_, '\n', buffer.size() - scanned_);
    if (nl == nullptr) {
      scanned_ = buffer.size();
      break;
    }
    const std::size_t end = static_cast<std::size_t>(static_cast<const char*>(nl) - buffer.data()) + 1;  // one past '\n'
    const std::size_t line_bytes = end - line_start_;
    if (line_bytes > limits_.max_line_bytes) return LineTooLong(buffer);
    if (end > limits_.max_head_bytes) return HeadTooLarge();
    if (line_bytes < 2 || buffer[end - 2] != '\r') {
      return Fail(HeadVerdict::kBadRequest, "Every line of the request head must end in CRLF (a bare LF was received).");
    }
    const std::string_view line = buffer.substr(line_start_, line_bytes - 2);
    line_start_ = scanned_ = end;
    if (line.find('\r') != std::string_view::npos) {
      return Fail(HeadVerdict::kBadRequest, "The request head holds a CR that does not end a line.");
    }
    HeadVerdict v = HeadVerdict::kIncomplete;
    if (!have_request_line_) {
      if (line.empty()) continue;  // RFC 9112 2.2: empty lines before a request line are ignored
      v = RequestLine(line);
    } else if (line.empty()) {
      return Finish(end);
    } else {
      v = HeaderLine(line);
    }
    if (v != HeadVerdict::kIncomplete) return v;
  }
  // The line still open: once it is max_line_bytes long without its LF it can
  // only end over the limit, so it is refused now rather than buffered further.
  if (buffer.size() - line_start_ >= limits_.max_line_bytes) return LineTooLong(buffer);
  if (buffer.size() > limits_.max_head_bytes) return HeadTooLarge();
  return HeadVerdict::kIncomplete;
}

HeadVerdict HeadScanner::RequestLine(std::string_view line) {
  have_request_line_ = true;
  const std::size_t sp1 = line.find(' ');
  const std::size_t sp2 = sp1 == std::string_view::npos ? sp1 : line.find(' ', sp1 + 1);
  if (sp1 == 0 || sp2 == std::string_view::npos || sp2 == sp1 + 1 || line.find(' ', sp2 + 1) != std::string_view::npos) {
    return Fail(HeadVerdict::kBadRequest, "The request line must be METHOD TARGET HTTP/1.1, got " + Printable(line) + ".");
  }
  const std::string_view version = line.substr(sp2 + 1);
  if (version != "HTTP/1.1" && version != "HTTP/1.0") {
    return Fail(HeadVerdict::kBadRequest, "Only HTTP/1.1 and HTTP/1.0 are served, got " + Printable(version) + ".");
  }
  head_.method = std::string(line.substr(0, sp1));
  const std::string_view target = line.substr(sp1 + 1, sp2 - sp1 - 1);
  head_.path = std::string(target.substr(0, target.find('?')));
  head_.http10 = version == "HTTP/1.0";
  head_.urgent = head_.method == "POST" && (head_.path == "/api/v1/estop" || head_.path == "/api/v1/cmd/stop");
  return HeadVerdict::kIncomplete;
}

HeadVerdict HeadScanner::HeaderLine(std::string_view line) {
  if (IsOws(line.front())) {
    return Fail(HeadVerdict::kBadRequest, "Folded header lines (a line starting with a space or tab) are not accepted.");
  }
  const std::size_t colon = line.find(':');
  if (colon == std::string_view::npos || colon == 0) {
    return Fail(HeadVerdict::kBadRequest, "A header line must be NAME: VALUE, got " + Printable(line) + ".");
  }
  const std::string_view name = line.substr(0, colon);
  if (IsOws(name.back())) {
    return Fail(HeadVerdict::kBadRequest, "No whitespace is allowed between a header name and ':' (" + Printable(name) + ").");
  }
  const std::string_view value = TrimOws(line.substr(colon + 1));
  if (IEquals(name, "Transfer-Encoding")) {
    transfer_encoding_ = true;
  } else if (IEquals(name, "Content-Length")) {
    // 1*DIGIT only; 19 digits cannot overflow 64 bits, and any such value is over the limit anyway.
    const bool digits = !value.empty() && value.size() <= 19 &&
                        std::all_of(value.begin(), value.end(), [](char c) { return c >= '0' && c <= '9'; });
    if (!digits) {
      return Fail(HeadVerdict::kBadRequest, "Content-Length must be a whole number of bytes, got " + Printable(value) + ".");
    }
    std::uint64_t n = 0;
    for (char c : value) n = n * 10 + static_cast<std::uint64_t>(c - '0');
    if (content_length_seen_ && n != content_length_) {
      return Fail(HeadVerdict::kBadRequest, "The request has two different Content-Length headers.");
    }
    content_length_seen_ = true;
    content_length_ = n;
  } else if (IEquals(name, "Expect")) {
    head_.expect_continue = IEquals(value, "100-continue");
  }
  return HeadVerdict::kIncomplete;
}

HeadVerdict HeadScanner::Finish(std::size_t head_end) {
  if (transfer_encoding_) {
    return Fail(HeadVerdict::kLengthRequired, "Transfer-Encoding (chunked bodies) is not accepted; send the body with a Content-Length of at most " +
                                                  std::to_string(limits_.max_body_bytes) + " bytes.");
  }
  if (content_length_ > limits_.max_body_bytes) {
    return Fail(HeadVerdict::kPayloadTooLarge, "The body (Content-Length " + std::to_string(content_length_) +
                                                   ") is larger than the limit of " + std::to_string(limits_.max_body_bytes) + " bytes.");
  }
  head_.head_bytes = head_end;
  head_.body_bytes = static_cast<std::size_t>(content_length_);
  done_ = HeadVerdict::kComplete;
  return done_;
}

bool OfferGzipOnly(std::string& request, std::size_t head_bytes) {
  static constexpr std::string_view kName = "accept-encoding:";
  bool changed = false;
  std::size_t line = request.find("\r\n");  // the first header line starts after the request line
  while (line != std::string::npos && line + 2 < head_bytes) {
    const std::size_t begin = line + 2;
    const std::size_t end = request.find("\r\n", begin);
    if (end == std::string::npos || end > head_bytes) break;
    const std::string_view header(request.data() + begin, end - begin);
    if (header.size() >= kName.size() && IEquals(header.substr(0, kName.size()), kName)) {
      std::string value(header.substr(kName.size()));
      for (char& c : value) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      const std::string offer = value.find("gzip") != std::string::npos ? " gzip" : " identity";
      if (TrimOws(value) != TrimOws(offer)) {
        request.replace(begin + kName.size(), end - begin - kName.size(), offer);
        head_bytes = head_bytes + offer.size() - (end - begin - kName.size());
        changed = true;
      }
      line = request.find("\r\n", begin);
    } else {
      line = end;
    }
  }
  return changed;
}

}  // namespace mecanumd::server
