#pragma once
// Classical CAN frames as SocketCAN carries them (struct can_frame from
// <linux/can.h>), with little-endian field access and the frame length on the
// wire. Pure: no sockets here.

#include <linux/can.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace mecanumd::can {

using Frame = ::can_frame;
static_assert(sizeof(Frame) == 16, "struct can_frame is 16 bytes (CAN_MTU)");

/// A standard-ID data frame with `len` bytes, the rest zeroed.
[[nodiscard]] inline Frame MakeFrame(std::uint32_t id, std::uint8_t len) {
  Frame f{};
  f.can_id = id & CAN_SFF_MASK;
  f.len = len;
  return f;
}

[[nodiscard]] inline bool IsStandardData(const Frame& f) {
  return (f.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) == 0;
}
[[nodiscard]] inline bool IsRtr(const Frame& f) { return (f.can_id & CAN_RTR_FLAG) != 0; }
[[nodiscard]] inline bool IsError(const Frame& f) { return (f.can_id & CAN_ERR_FLAG) != 0; }
[[nodiscard]] inline std::uint32_t StandardId(const Frame& f) { return f.can_id & CAN_SFF_MASK; }

inline void PutU16(Frame& f, std::size_t at, std::uint16_t v) {
  f.data[at] = static_cast<std::uint8_t>(v);
  f.data[at + 1] = static_cast<std::uint8_t>(v >> 8);
}
inline void PutU32(Frame& f, std::size_t at, std::uint32_t v) {
  for (std::size_t i = 0; i < 4; ++i) f.data[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline void PutI32(Frame& f, std::size_t at, std::int32_t v) { PutU32(f, at, static_cast<std::uint32_t>(v)); }
inline void PutF32(Frame& f, std::size_t at, float v) {
  std::uint32_t bits = 0;
  std::memcpy(&bits, &v, sizeof bits);  // IEEE-754 binary32 on every Linux target
  PutU32(f, at, bits);
}
[[nodiscard]] inline std::uint16_t GetU16(const Frame& f, std::size_t at) {
  return static_cast<std::uint16_t>(f.data[at] | (f.data[at + 1] << 8));
}
[[nodiscard]] inline std::uint32_t GetU32(const Frame& f, std::size_t at) {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(f.data[at + i]) << (8 * i);
  return v;
}
[[nodiscard]] inline std::int32_t GetI32(const Frame& f, std::size_t at) { return static_cast<std::int32_t>(GetU32(f, at)); }
[[nodiscard]] inline float GetF32(const Frame& f, std::size_t at) {
  const std::uint32_t bits = GetU32(f, at);
  float v = 0.0F;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

/// Bits one standard-ID frame with `data_len` bytes takes on the bus, worst
/// case: SOF..CRC (34 + 8n bits) with the maximum stuffing, then CRC and ACK
/// delimiters, ACK, EOF and the 3-bit interframe space. 8 bytes -> 135 bits
/// (111 without stuffing).
[[nodiscard]] constexpr int WorstCaseFrameBits(int data_len) {
  const int stuffable = 34 + 8 * data_len;
  return stuffable + (stuffable - 1) / 4 + 13;
}

/// A fixed-capacity list of frames to send (no allocation on the loop).
template <std::size_t N>
struct FrameList {
  std::array<Frame, N> frames{};
  std::size_t size{0};
  /// Returns false (and drops the frame) when full; callers size N for a cycle.
  bool Push(const Frame& f) {
    if (size >= N) return false;
    frames[size++] = f;
    return true;
  }
  void Clear() { size = 0; }
};

}  // namespace mecanumd::can
