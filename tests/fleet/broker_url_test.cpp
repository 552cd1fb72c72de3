// The fleet adapter's broker URL (server/fleet/mqtt_client.hpp).

#include "server/fleet/mqtt_client.hpp"

#include <gtest/gtest.h>

using mecanumd::server::ParseBrokerUrl;

TEST(BrokerUrl, HostPortAndTls) {
  auto a = ParseBrokerUrl("mqtt://broker.local");
  EXPECT_EQ(a.host, "broker.local");
  EXPECT_EQ(a.port, 1883);
  EXPECT_FALSE(a.tls);
  auto b = ParseBrokerUrl("mqtts://10.0.0.5:9883/");
  EXPECT_EQ(b.host, "10.0.0.5");
  EXPECT_EQ(b.port, 9883);
  EXPECT_TRUE(b.tls);
  EXPECT_EQ(ParseBrokerUrl("mqtts://h").port, 8883);
  auto v6 = ParseBrokerUrl("mqtt://[::1]:1884");
  EXPECT_EQ(v6.host, "::1");
  EXPECT_EQ(v6.port, 1884);
}

TEST(BrokerUrl, BadOnesNameTheRule) {
  for (const char* url : {"tcp://h:1883", "mqtt://", "mqtt://h:0", "mqtt://h:99999", "mqtt://h:x", "mqtt://user@h", "mqtt://[::1"}) {
    EXPECT_THROW((void)ParseBrokerUrl(url), std::invalid_argument) << url;
  }
}
