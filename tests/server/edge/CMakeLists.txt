# The Host/Origin policy and the token check (label "rest": they guard every route).
add_executable(edge_policy_test edge_policy_test.cpp)
target_link_libraries(edge_policy_test PRIVATE mecanumd_edge GTest::gtest_main)
gtest_discover_tests(edge_policy_test PROPERTIES LABELS rest)
