cmake_minimum_required(VERSION 3.25)
project(mecanumd VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(MECANUMD_WERROR "Treat warnings as errors" OFF)
option(MECANUMD_BUILD_TESTS "Build the tests" ON)
option(MECANUMD_BUILD_BENCH "Build the benchmarks" ON)
# The browser, container and deploy suites exercise no C++ of their own: the
# sanitizer presets leave them out.
option(MECANUMD_BUILD_SYSTEM_TESTS "Build the browser, container and deploy test suites" ON)
option(MECANUMD_BUILD_FUZZ "Build the libFuzzer targets (clang; the fuzz preset)" OFF)

add_compile_options(-Wall -Wextra -Wpedantic)
if(MECANUMD_WERROR)
  add_compile_options(-Werror)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(spdlog REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
# Debian's cpp-httplib ships only a pkg-config file, no CMake package.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(Boost 1.74 REQUIRED)

add_compile_definitions(MECANUMD_VERSION="${PROJECT_VERSION}")

add_subdirectory(core)
add_subdirectory(server)
add_subdirectory(cli)

if(MECANUMD_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

if(MECANUMD_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

if(MECANUMD_BUILD_BENCH)
  find_package(benchmark QUIET)
  add_subdirectory(bench)
endif()
