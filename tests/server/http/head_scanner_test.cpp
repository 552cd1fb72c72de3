// The HTTP front's framing of requests (server/http/head_scanner.hpp): where a
// request ends, and every limit refused as soon as the bytes show it, before
// more of them would have to be buffered.

#include "server/http/head_scanner.hpp"

#include <gtest/gtest.h>

#include <string>

namespace mecanumd::server {
namespace {

HeadVerdict ScanAll(HeadScanner& s, const std::string& bytes) { return s.Scan(bytes); }

// Feeds `bytes` one byte at a time, as a trickling client would, and returns
// the first verdict that is not kIncomplete (and at which byte count).
std::pair<HeadVerdict, std::size_t> Trickle(HeadScanner& s, const std::string& bytes) {
  std::string buffer;
  for (char c : bytes) {
    buffer += c;
    const HeadVerdict v = s.Scan(buffer);
    if (v != HeadVerdict::kIncomplete) return {v, buffer.size()};
  }
  return {HeadVerdict::kIncomplete, buffer.size()};
}

TEST(HeadScanner, FramesAGetWithoutBody) {
  HeadScanner s;
  const std::string req = "GET /api/v1/state HTTP/1.1\r\nHost: x\r\n\r\n";
  ASSERT_EQ(ScanAll(s, req), HeadVerdict::kComplete);
  EXPECT_EQ(s.head().head_bytes, req.size());
  EXPECT_EQ(s.head().body_bytes, 0u);
  EXPECT_EQ(s.head().method, "GET");
  EXPECT_EQ(s.head().path, "/api/v1/state");
  EXPECT_FALSE(s.head().urgent);
  EXPECT_FALSE(s.head().http10);
}

TEST(HeadScanner, FramesAPostByContentLengthAndLeavesThePipelinedRest) {
  HeadScanner s;
  const std::string head = "POST /api/v1/cmd/twist HTTP/1.1\r\nHost: x\r\ncontent-length:  11 \r\nContent-Type: application/json\r\n\r\n";
  const std::string next = "GET /healthz HTTP/1.1\r\n\r\n";
  std::string buffer = head + R"({"vx":0.1})" + " " + next;
  ASSERT_EQ(s.Scan(buffer), HeadVerdict::kComplete);
  EXPECT_EQ(s.head().head_bytes, head.size());
  EXPECT_EQ(s.head().body_bytes, 11u);
  EXPECT_EQ(buffer.substr(s.head().total_bytes()), next);

  buffer.erase(0, s.head().total_bytes());
  s.Reset();
  ASSERT_EQ(s.Scan(buffer), HeadVerdict::kComplete);
  EXPECT_EQ(s.head().path, "/healthz");
  EXPECT_EQ(s.head().total_bytes(), next.size());
}

TEST(HeadScanner, ByteByByteGivesTheSameFrameAtTheBlankLine) {
  HeadScanner s;
  const std::string req = "PATCH /api/v1/config?x=1 HTTP/1.1\r\nHost: x\r\nContent-Length: 2\r\n\r\n{}";
  const auto [verdict, at] = Trickle(s, req);
  ASSERT_EQ(verdict, HeadVerdict::kComplete);
  EXPECT_EQ(at, req.size() - 2);  // decided at the blank line, before the body
  EXPECT_EQ(s.head().path, "/api/v1/config");
  EXPECT_EQ(s.head().body_bytes, 2u);
}

TEST(HeadScanner, IgnoresEmptyLinesBeforeTheRequestLine) {
  HeadScanner s;
  const std::string req = "\r\n\r\nGET / HTTP/1.1\r\n\r\n";
  ASSERT_EQ(s.Scan(req), HeadVerdict::kComplete);
  EXPECT_EQ(s.head().head_bytes, req.size());
  EXPECT_EQ(s.head().method, "GET");
}

TEST(HeadScanner, MarksEStopAndStopAsUrgentOnly) {
  const auto urgent = [](const std::string& line) {
    HeadScanner s;
    EXPECT_EQ(s.Scan(line + "\r\nHost: x\r\n\r\n"), HeadVerdict::kComplete) << line;
    return s.head().urgent;
  };
  EXPECT_TRUE(urgent("POST /api/v1/estop HTTP/1.1"));
  EXPECT_TRUE(urgent("POST /api/v1/cmd/stop?now=1 HTTP/1.1"));
  EXPECT_FALSE(urgent("DELETE /api/v1/estop HTTP/1.1"));
  EXPECT_FALSE(urgent("GET /api/v1/estop HTTP/1.1"));
  EXPECT_FALSE(urgent("POST /api/v1/estopx HTTP/1.1"));
  EXPECT_FALSE(urgent("POST /api/v1/cmd/twist HTTP/1.1"));
}

TEST(HeadScanner, SeesExpectContinueAndHttp10) {
  HeadScanner a;
  ASSERT_EQ(a.Scan("POST /x HTTP/1.1\r\nexpect: 100-Continue\r\nContent-Length: 3\r\n\r\n"), HeadVerdict::kComplete);
  EXPECT_TRUE(a.head().expect_continue);
  HeadScanner b;
  ASSERT_EQ(b.Scan("GET /x HTTP/1.0\r\n\r\n"), HeadVerdict::kComplete);
  EXPECT_TRUE(b.head().http10);
  EXPECT_FALSE(b.head().expect_continue);
}

TEST(HeadScanner, RefusesAnOverlongRequestLineBeforeItEnds) {
  HeadScanner s;
  const std::string line = "GET /" + std::string(20000, 'a');  // no CRLF ever comes
  const auto [verdict, at] = Trickle(s, line);
  EXPECT_EQ(verdict, HeadVerdict::kUriTooLong);
  EXPECT_EQ(at, 8192u);  // refused at the limit, not buffered past it
  EXPECT_NE(s.error().find("8192"), std::string::npos) << s.error();
}

TEST(HeadScanner, RefusesAnOverlongHeaderLineBeforeItEndsAndNamesIt) {
  HeadScanner s;
  const std::string head = "GET / HTTP/1.1\r\nHost: x\r\n";
  const std::string bytes = head + "X-Filler: " + std::string(100000, 'b');
  std::string buffer = head;
  ASSERT_EQ(s.Scan(buffer), HeadVerdict::kIncomplete);
  // In 1 KiB reads, as a socket would deliver them.
  HeadVerdict v = HeadVerdict::kIncomplete;
  std::size_t pos = head.size();
  while (v == HeadVerdict::kIncomplete && pos < bytes.size()) {
    buffer += bytes.substr(pos, 1024);
    pos += 1024;
    v = s.Scan(buffer);
  }
  EXPECT_EQ(v, HeadVerdict::kHeaderTooLarge);
  EXPECT_LE(buffer.size(), head.size() + 8192 + 1024);
  EXPECT_NE(s.error().find("X-Filler"), std::string::npos) << s.error();
}

TEST(HeadScanner, AcceptsALineOfExactlyTheLimit) {
  HeadScanner s;
  const std::string line = "X-A: " + std::string(8192 - 5 - 2, 'c') + "\r\n";
  ASSERT_EQ(line.size(), 8192u);
  EXPECT_EQ(s.Scan("GET / HTTP/1.1\r\n" + line + "\r\n"), HeadVerdict::kComplete);
  HeadScanner over;
  const std::string longer = "X-A: " + std::string(8192 - 5 - 1, 'c') + "\r\n";
  EXPECT_EQ(over.Scan("GET / HTTP/1.1\r\n" + longer + "\r\n"), HeadVerdict::kHeaderTooLarge);
}

TEST(HeadScanner, RefusesAnOversizedHeadOfShortLines) {
  HeadScanner s;
  std::string bytes = "GET / HTTP/1.1\r\n";
  for (int i = 0; i < 2000; ++i) bytes += "X-" + std::to_string(i) + ": vvvvvvvvvv\r\n";
  const auto [verdict, at] = Trickle(s, bytes);
  EXPECT_EQ(verdict, HeadVerdict::kHeaderTooLarge);
  EXPECT_LE(at, 16384u + 1);
  EXPECT_NE(s.error().find("16384"), std::string::npos) << s.error();
}

TEST(HeadScanner, RefusesTransferEncodingWhateverItsValue) {
  for (const std::string te : {"Transfer-Encoding: chunked", "transfer-encoding: gzip, chunked", "TRANSFER-ENCODING: identity"}) {
    HeadScanner s;
    EXPECT_EQ(s.Scan("POST /api/v1/cmd/twist HTTP/1.1\r\nHost: x\r\n" + te + "\r\n\r\n"), HeadVerdict::kLengthRequired) << te;
    EXPECT_NE(s.error().find("Content-Length"), std::string::npos) << s.error();
  }
  HeadScanner both;  // with a Content-Length too: the classic smuggling pair
  EXPECT_EQ(both.Scan("POST /x HTTP/1.1\r\nContent-Length: 4\r\nTransfer-Encoding: chunked\r\n\r\n"), HeadVerdict::kLengthRequired);
}

TEST(HeadScanner, RefusesABodyOverTheLimitFromItsContentLength) {
  HeadScanner at_limit;
  EXPECT_EQ(at_limit.Scan("POST /x HTTP/1.1\r\nContent-Length: 65536\r\n\r\n"), HeadVerdict::kComplete);
  HeadScanner over;
  EXPECT_EQ(over.Scan("POST /x HTTP/1.1\r\nContent-Length: 65537\r\n\r\n"), HeadVerdict::kPayloadTooLarge);
  HeadScanner huge;
  EXPECT_EQ(huge.Scan("POST /x HTTP/1.1\r\nContent-Length: 67108864\r\n\r\n"), HeadVerdict::kPayloadTooLarge);
  EXPECT_NE(huge.error().find("67108864"), std::string::npos) << huge.error();
  EXPECT_NE(huge.error().find("65536"), std::string::npos) << huge.error();
}

TEST(HeadScanner, RefusesContentLengthsThatAreNotOneWholeNumber) {
  for (const std::string value : {"abc", "-1", "+5", "1 2", "", "0x10", "5,5", "99999999999999999999"}) {
    HeadScanner s;
    EXPECT_EQ(s.Scan("POST /x HTTP/1.1\r\nContent-Length: " + value + "\r\n\r\n"), HeadVerdict::kBadRequest) << value;
  }
  HeadScanner twice;
  EXPECT_EQ(twice.Scan("POST /x HTTP/1.1\r\nContent-Length: 2\r\nContent-Length: 3\r\n\r\n"), HeadVerdict::kBadRequest);
  HeadScanner same;
  EXPECT_EQ(same.Scan("POST /x HTTP/1.1\r\nContent-Length: 2\r\nContent-Length: 2\r\n\r\n"), HeadVerdict::kComplete);
}

TEST(HeadScanner, RefusesFramingItCannotTrust) {
  for (const std::string& bytes : {
           std::string("GET / HTTP/1.1\nHost: x\n\n"),                         // bare LF
           std::string("GET / HTTP/1.1\r\nHost: x\r\n folded\r\n\r\n"),        // obs-fold
           std::string("GET / HTTP/1.1\r\nContent-Length : 5\r\n\r\n"),        // space before ':'
           std::string("GET / HTTP/1.1\r\nno colon here\r\n\r\n"),             // not a field
           std::string("GET / HTTP/1.1\r\nX: a\rb\r\n\r\n"),                   // bare CR
           std::string("GET / HTTP/2.0\r\n\r\n"),                              // not HTTP/1.x
           std::string("GET /\r\n\r\n"),                                       // no version
           std::string("\x01\x02\xff\r\n\r\n", 7),                            // not HTTP
       }) {
    HeadScanner s;
    EXPECT_EQ(s.Scan(bytes), HeadVerdict::kBadRequest) << bytes;
    EXPECT_FALSE(s.error().empty());
  }
}

TEST(HeadScanner, AVerdictStaysOnceGiven) {
  HeadScanner s;
  std::string buffer = "POST /x HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n";
  ASSERT_EQ(s.Scan(buffer), HeadVerdict::kLengthRequired);
  buffer += "5\r\nhello\r\n0\r\n\r\n";
  EXPECT_EQ(s.Scan(buffer), HeadVerdict::kLengthRequired);
}

TEST(OfferGzipOnly, ABrowsersOfferBecomesGzipAndTheBodyIsUntouched) {
  const std::string body = R"({"x_m":1,"y_m":2})";
  std::string request = "POST /api/v1/motion/plan HTTP/1.1\r\nHost: a\r\naccept-encoding: gzip, deflate, br, zstd\r\n"
                        "Content-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body;
  const std::size_t head = request.find("\r\n\r\n") + 4;
  EXPECT_TRUE(OfferGzipOnly(request, head));
  EXPECT_EQ(request, "POST /api/v1/motion/plan HTTP/1.1\r\nHost: a\r\naccept-encoding: gzip\r\nContent-Length: " +
                         std::to_string(body.size()) + "\r\n\r\n" + body);
}

TEST(OfferGzipOnly, BrotliAloneBecomesIdentityAndOtherRequestsStayAsTheyAre) {
  std::string br = "GET / HTTP/1.1\r\nAccept-Encoding: br\r\nX: y\r\n\r\n";
  EXPECT_TRUE(OfferGzipOnly(br, br.size()));
  EXPECT_EQ(br, "GET / HTTP/1.1\r\nAccept-Encoding: identity\r\nX: y\r\n\r\n");
  for (std::string same : {std::string("GET / HTTP/1.1\r\nAccept-Encoding: gzip\r\n\r\n"), std::string("GET / HTTP/1.1\r\nHost: a\r\n\r\n"),
                           // in the body, not the head: left alone
                           std::string("POST / HTTP/1.1\r\nContent-Length: 22\r\n\r\nAccept-Encoding: br\r\n\r\n")}) {
    const std::string before = same;
    EXPECT_FALSE(OfferGzipOnly(same, same.find("\r\n\r\n") + 4));
    EXPECT_EQ(same, before);
  }
}

}  // namespace
}  // namespace mecanumd::server
