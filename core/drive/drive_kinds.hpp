#pragma once
// The one registry of drive kinds: the config schema accepts exactly these
// names and the factory builds exactly these (core/drive/drive_factory.cpp).

#include <array>
#include <optional>
#include <string>
#include <string_view>

namespace mecanumd {

enum class DriveKind : unsigned char { kSim, kSocketCan };

struct DriveKindEntry {
  DriveKind kind;
  std::string_view name;
};

inline constexpr std::array<DriveKindEntry, 2> kDriveKinds{{{DriveKind::kSim, "sim"}, {DriveKind::kSocketCan, "socketcan"}}};

[[nodiscard]] inline std::optional<DriveKind> FindDriveKind(std::string_view name) {
  for (const DriveKindEntry& e : kDriveKinds) {
    if (e.name == name) return e.kind;
  }
  return std::nullopt;
}

/// "\"sim\", \"socketcan\"" for messages.
[[nodiscard]] inline std::string DriveKindList() {
  std::string out;
  for (const DriveKindEntry& e : kDriveKinds) out += (out.empty() ? "\"" : ", \"") + std::string(e.name) + "\"";
  return out;
}

}  // namespace mecanumd
