# Unit tests of the HTTP edge's pure parts (ctest label "rest"); the edge's
# behaviour against the real binary is in tests/server/rest/edge_test.cpp.
add_executable(head_scanner_test head_scanner_test.cpp)
target_link_libraries(head_scanner_test PRIVATE mecanumd_http GTest::gtest_main)
gtest_discover_tests(head_scanner_test PROPERTIES LABELS rest)
