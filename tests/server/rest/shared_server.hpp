#pragma once
// One mecanumd per test process for the tests that only need the default
// preset; tests needing their own config start their own MecanumdProcess.

#include "tests/server/support/mecanumd_process.hpp"

#include <memory>

namespace mecanumd::server_test {

inline MecanumdProcess& SharedServer() {
  static std::unique_ptr<MecanumdProcess> server = std::make_unique<MecanumdProcess>();
  return *server;
}

}  // namespace mecanumd::server_test
