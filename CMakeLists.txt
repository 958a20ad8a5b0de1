cmake_minimum_required(VERSION 3.22)
project(piconet VERSION 0.1.0 LANGUAGES CXX)

# Options -------------------------------------------------------------------
option(PICONET_WARNINGS "Build piconet targets with -Wall -Wextra -Wpedantic" ON)
option(PICONET_WERROR "Treat warnings as errors" OFF)
option(PICONET_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(PICONET_SANITIZE_THREAD "Build with ThreadSanitizer (preset tsan: the targets that start a thread)" OFF)
option(PICONET_BUILD_TESTS "Build the unit and integration tests" ON)
option(PICONET_BUILD_UNIT_TESTS "With PICONET_BUILD_TESTS: build the GoogleTest unit tests too" ON)
option(PICONET_BUILD_BENCHMARKS "Build the Google Benchmark binaries" ON)
option(PICONET_BUILD_FUZZERS "Build the libFuzzer targets (needs clang)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(PiconetOptions)

# Dependencies: all from Debian 12's packages (scripts/setup installs them) ---
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(spdlog 1.10 REQUIRED)
find_package(fmt 9 REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(CLI11 2.1 REQUIRED)
find_package(Threads REQUIRED)

# Layers: dependencies point down only (leader -> view -> net, follower -> net;
# net -> acl -> common)
add_subdirectory(common)
add_subdirectory(acl)
add_subdirectory(net)
add_subdirectory(view)
add_subdirectory(leader)
add_subdirectory(follower)

if(PICONET_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(PICONET_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

if(PICONET_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
