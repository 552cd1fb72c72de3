// End to end: the real mecanumd binary, a real WebSocket client and the REST API.
#include "tests/server/ws/mecanumd_process.hpp"
#include "tests/server/ws/ws_test_client.hpp"

#include <gtest/gtest.h>

int main_placeholder();
