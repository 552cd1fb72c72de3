// The frame transport: a socketpair carries struct can_frame one per
// message, never blocks, and reports a full queue; the real PF_CAN path
// opens and binds where the kernel has SocketCAN and a vcan interface.

#include "core/drive/can/can_socket.hpp"
#include "core/drive/can/odrive_protocol.hpp"

#include <gtest/gtest.h>

#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <chrono>
#include <cstdlib>
#include <string>

namespace mecanumd::can {
namespace {

TEST(CanSocket, PairCarriesWholeFramesInOrder) {
  auto [host, bus] = CanSocket::Pair();
  ASSERT_EQ(host.TrySend(odrive::SetInputVel(3, 2.5F)), SendResult::kOk);
  ASSERT_EQ(host.TrySend(odrive::Estop(1)), SendResult::kOk);
  Frame f{};
  ASSERT_EQ(bus.TryReceive(f), ReceiveResult::kFrame);
  EXPECT_EQ(f.can_id, 0x06DU);
  EXPECT_EQ(f.len, 8);
  EXPECT_EQ(f.data[3], 0x40);
  ASSERT_EQ(bus.TryReceive(f), ReceiveResult::kFrame);
  EXPECT_EQ(f.can_id, 0x022U);
  EXPECT_EQ(f.len, 0);
  EXPECT_EQ(bus.TryReceive(f), ReceiveResult::kEmpty);
}

TEST(CanSocket, FullQueueIsReportedAtOnceNotWaitedFor) {
  auto [host, bus] = CanSocket::Pair();
  const auto start = std::chrono::steady_clock::now();
  int sent = 0;
  SendResult r = SendResult::kOk;
  for (int i = 0; i < 100000 && r == SendResult::kOk; ++i) {
    r = host.TrySend(odrive::SetInputVel(1, 1.0F));
    if (r == SendResult::kOk) ++sent;
  }
  EXPECT_EQ(r, SendResult::kQueueFull);
  EXPECT_GT(sent, 0);
  // Generous: "it answers at all" (a blocking write would hang here).
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(10));
  Frame f{};
  ASSERT_EQ(bus.TryReceive(f), ReceiveResult::kFrame);  // space again
  EXPECT_EQ(host.TrySend(odrive::SetInputVel(1, 1.0F)), SendResult::kOk);
}

TEST(CanSocket, ClosedPeerIsAnErrorNotAFrame) {
  auto [host, bus] = CanSocket::Pair();
  bus.Close();
  Frame f{};
  EXPECT_EQ(host.TryReceive(f), ReceiveResult::kError);
  EXPECT_EQ(host.TrySend(odrive::Estop(1)), SendResult::kError);
}

TEST(CanSocket, OpenInterfaceNamesAMissingInterface) {
  try {
    (void)CanSocket::OpenInterface("nosuchcan7");
    FAIL() << "opened a missing interface";
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("nosuchcan7"), std::string::npos) << m;
  }
  EXPECT_THROW((void)CanSocket::OpenInterface("a-name-longer-than-15"), std::runtime_error);
}

// The real PF_CAN path: socket(PF_CAN, SOCK_RAW, CAN_RAW), error filter, bind
// by name, a frame out and back (a second socket on the same vcan sees it).
TEST(CanSocket, RealPfCanOnVcan) {
  const int probe = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (probe < 0) {
    const int e = errno;
    GTEST_SKIP() << "this kernel has no SocketCAN (socket(PF_CAN) failed: " << std::strerror(e)
                 << "); run where `modprobe vcan` works";
  }
  ::close(probe);
  const char* env = std::getenv("MECANUMD_TEST_VCAN");
  const std::string name = env != nullptr ? env : "vcan0";
  if (if_nametoindex(name.c_str()) == 0) {
    GTEST_SKIP() << "no interface " << name << " (ip link add dev " << name << " type vcan && ip link set " << name
                 << " up; or set MECANUMD_TEST_VCAN)";
  }
  CanSocket a = CanSocket::OpenInterface(name);
  CanSocket b = CanSocket::OpenInterface(name);
  ASSERT_EQ(a.TrySend(odrive::SetInputVel(3, 2.5F)), SendResult::kOk);
  ASSERT_TRUE(b.WaitReadable(1000));
  Frame f{};
  ASSERT_EQ(b.TryReceive(f), ReceiveResult::kFrame);
  EXPECT_EQ(f.can_id, 0x06DU);
  EXPECT_EQ(f.data[3], 0x40);
}

}  // namespace
}  // namespace mecanumd::can
