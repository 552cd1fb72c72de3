# Benchmarks (Google Benchmark). The top-level find_package(benchmark) is QUIET:
# each section below builds only if benchmark_FOUND. Measure in a Release build
# (cmake --preset release). Other areas: append your own section below.

# --- kinematics: one control step (IK + saturation + FK + odometry), 4 wheels ---
# Replaces the global operator new to count allocations: keep it its own binary.
if(benchmark_FOUND)
  add_executable(kinematics_bench kinematics_bench.cpp)
  target_link_libraries(kinematics_bench PRIVATE mecanumd_kinematics mecanumd_config benchmark::benchmark)
  target_compile_definitions(kinematics_bench PRIVATE MECANUMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# --- control loop timing (core/loop): wake-up latency of the real-time loop ---
# Not a Google Benchmark: a plain program, always built when the loop exists;
# bench/loop_vs_cyclictest.sh runs it beside cyclictest.
if(TARGET mecanumd_loop)
  add_executable(loop_timing loop_timing.cpp)
  target_link_libraries(loop_timing PRIVATE mecanumd_loop)
  target_compile_definitions(loop_timing PRIVATE MECANUMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# --- HTTP (server/, REST helper): mecanumd's GET /api/v1/state vs a bare ---
# cpp-httplib handler with a same-size body; bench/http_bench.sh runs both
# under wrk and cyclictest. Plain program, built whenever cpp-httplib is found.
add_executable(bare_httplib bare_httplib.cpp)
target_link_libraries(bare_httplib PRIVATE PkgConfig::HTTPLIB Threads::Threads)

# --- WebSocket (server/ws, WebSocket helper): N clients subscribed to telemetry ---
# against a running mecanumd; bench/ws_bench.sh runs 1/10/50/100 clients beside
# cyclictest. Plain program (a Beast client), built whenever the WebSocket server is.
if(TARGET mecanumd_ws)
  add_executable(ws_bench ws_bench.cpp)
  target_include_directories(ws_bench SYSTEM PRIVATE ${Boost_INCLUDE_DIRS})
  target_link_libraries(ws_bench PRIVATE nlohmann_json::nlohmann_json Boost::headers PkgConfig::HTTPLIB Threads::Threads)
endif()

# --- planned motion (core/motion, issue 12): planning time for 2/20/200 waypoints, ---
# the loop's cost per cycle tracking vs streaming twists, executed vs planned
# duration. Plain program, built whenever the loop is.
if(TARGET mecanumd_loop)
  add_executable(motion_bench motion_bench.cpp)
  target_link_libraries(motion_bench PRIVATE mecanumd_loop mecanumd_motion)
  target_compile_definitions(motion_bench PRIVATE MECANUMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
