// The Host and Origin policy and the token check, as pure functions.

#include "server/edge/auth.hpp"
#include "server/edge/edge_policy.hpp"

#include <gtest/gtest.h>

namespace mecanumd::server {
namespace {

EdgePolicy Policy(std::vector<std::string> allowed_hosts = {}, std::vector<std::string> allowed_origins = {}) {
  EdgePolicySettings s;
  s.allowed_hosts = std::move(allowed_hosts);
  s.allowed_origins = std::move(allowed_origins);
  s.machine_names = {"Robot", "robot.local"};
  s.is_local_address = [](const std::string& ip) { return ip == "192.168.1.20" || ip == "fe80::1"; };
  s.http_port = 8080;
  return EdgePolicy(std::move(s));
}

TEST(Auth, ReadsBearerCaseInsensitively) {
  EXPECT_EQ(BearerToken("Bearer abc"), "abc");
  EXPECT_EQ(BearerToken("bearer   abc \t"), "abc");
  EXPECT_EQ(BearerToken("Basic abc"), std::nullopt);
  EXPECT_EQ(BearerToken("Bearer "), std::nullopt);
  EXPECT_EQ(BearerToken("Bearer    "), std::nullopt);
  EXPECT_EQ(BearerToken(""), std::nullopt);
}

TEST(Auth, TokenMatchesComparesWholeStrings) {
  EXPECT_TRUE(TokenMatches("abc", "abc"));
  EXPECT_FALSE(TokenMatches("abc", "abd"));
  EXPECT_FALSE(TokenMatches("abc", "ab"));
  EXPECT_FALSE(TokenMatches("abc", "abcabc"));  // the index wraps; the length check still fails
  EXPECT_FALSE(TokenMatches("abc", ""));
  EXPECT_FALSE(TokenMatches("", ""));  // no token configured never matches
  EXPECT_FALSE(TokenMatches("", "x"));
  EXPECT_FALSE(TokenMatches(std::string("a\0b", 3), std::string("a\0c", 3)));
}

TEST(EdgePolicy, HostHeaderParsing) {
  EXPECT_EQ(HostOfHeader("Robot.Local.:8080"), "robot.local");
  EXPECT_EQ(HostOfHeader("[::1]:8080"), "::1");
  EXPECT_EQ(HostOfHeader("127.0.0.1"), "127.0.0.1");
  EXPECT_EQ(HostOfHeader("a b"), std::nullopt);
  EXPECT_EQ(HostOfHeader("host:"), std::nullopt);
  EXPECT_EQ(HostOfHeader("host:99999"), std::nullopt);
  EXPECT_EQ(HostOfHeader("[nothex]:80"), std::nullopt);
  EXPECT_EQ(HostOfHeader(""), std::nullopt);
}

TEST(EdgePolicy, AcceptsIpLiteralsLocalhostAndOwnNames) {
  const EdgePolicy p = Policy({"ops.example"});
  for (const char* host : {"127.0.0.1:8080", "10.1.2.3", "[::1]:8080", "[2001:db8::5]", "localhost:8080", "LOCALHOST",
                           "dash.localhost:8080", "robot", "robot.local:8080", "ops.example:8080", "OPS.example."}) {
    EXPECT_FALSE(p.CheckHost(std::string_view(host))) << host;
  }
  EXPECT_FALSE(p.CheckHost(std::nullopt));  // HTTP/1.0 without Host
}

TEST(EdgePolicy, RefusesOtherHostsNamingTheSetting) {
  const EdgePolicy p = Policy();
  for (const char* host : {"attacker.example:8080", "robot.attacker.example", "localhost.attacker.example", "", "a b", "x:y:z"}) {
    const auto refused = p.CheckHost(std::string_view(host));
    ASSERT_TRUE(refused) << host;
    EXPECT_EQ(refused->status, 421);
    EXPECT_EQ(refused->code, "host_not_allowed");
    EXPECT_NE(refused->message.find("server.allowed_hosts"), std::string::npos);
  }
}

TEST(EdgePolicy, OriginParsing) {
  const auto o = ParseOrigin("HTTP://Robot.local:8080");
  ASSERT_TRUE(o);
  EXPECT_EQ(o->scheme, "http");
  EXPECT_EQ(o->host, "robot.local");
  EXPECT_EQ(o->port, 8080);
  EXPECT_EQ(ParseOrigin("https://ops.example")->port, 443);
  EXPECT_EQ(ParseOrigin("http://[::1]:8080")->host, "::1");
  for (const char* bad : {"null", "file://", "http://a/b", "http://u@a", "ftp://a", "http://a:0", "http://a:x", "http:/a", ""}) {
    EXPECT_FALSE(ParseOrigin(bad)) << bad;
  }
}

TEST(EdgePolicy, AcceptsTheServersOwnOriginsAndAbsentOrigin) {
  const EdgePolicy p = Policy({"ops.example"});
  EXPECT_FALSE(p.CheckOrigin(std::nullopt));
  for (const char* origin : {"http://127.0.0.1:8080", "http://localhost:8080", "http://[::1]:8080", "http://robot:8080",
                             "http://ROBOT.local:8080", "http://192.168.1.20:8080", "http://[fe80::1]:8080",
                             "http://ops.example:8080"}) {
    EXPECT_FALSE(p.CheckOrigin(std::string_view(origin))) << origin;
  }
}

TEST(EdgePolicy, RefusesForeignOriginsEvenOnOurPortOrAddress) {
  const EdgePolicy p = Policy();
  for (const char* origin : {"http://attacker.example", "http://attacker.example:8080",
                             "http://6.6.6.6:8080",          // an IP literal that is not ours
                             "http://127.0.0.1:9999",        // another local server's page
                             "https://localhost:8080",       // not what we serve
                             "null", "file://", "garbage"}) {
    const auto refused = p.CheckOrigin(std::string_view(origin));
    ASSERT_TRUE(refused) << origin;
    EXPECT_EQ(refused->status, 403);
    EXPECT_EQ(refused->code, "origin_not_allowed");
    EXPECT_NE(refused->message.find("server.allowed_origins"), std::string::npos);
  }
}

TEST(EdgePolicy, AllowedOriginsAreMatchedExactlyAfterNormalising) {
  const EdgePolicy p = Policy({}, {"https://ops.example", "http://10.0.0.9:3000"});
  EXPECT_FALSE(p.CheckOrigin(std::string_view("https://ops.example")));
  EXPECT_FALSE(p.CheckOrigin(std::string_view("https://OPS.example:443")));
  EXPECT_FALSE(p.CheckOrigin(std::string_view("http://10.0.0.9:3000")));
  EXPECT_TRUE(p.CheckOrigin(std::string_view("http://ops.example")));
  EXPECT_TRUE(p.CheckOrigin(std::string_view("https://ops.example:8443")));
}

TEST(EdgePolicy, FollowsTheBoundPort) {
  EdgePolicy p = Policy();
  p.SetHttpPort(43000);
  EXPECT_FALSE(p.CheckOrigin(std::string_view("http://127.0.0.1:43000")));
  EXPECT_TRUE(p.CheckOrigin(std::string_view("http://127.0.0.1:8080")));
}

}  // namespace
}  // namespace mecanumd::server
