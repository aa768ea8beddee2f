cmake_minimum_required(VERSION 3.25)
project(boomsense VERSION 0.1.0 LANGUAGES C CXX)

# Host: C++20 everywhere. The firmware cross-build (BOOMSENSE_FIRMWARE_ONLY)
# builds only firmware/ and protocol/ with the toolchain file of cmake/.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(BOOMSENSE_WERROR "Treat warnings as errors" OFF)
option(BOOMSENSE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# UBSan checks left out of BOOMSENSE_SANITIZE (comma-separated, e.g.
# "null,alignment"): the ci-debug preset leaves out the ones ASan or the fuzz
# preset already cover, a third of its compile time (docs/performance.md).
set(BOOMSENSE_UBSAN_SKIP "" CACHE STRING "UBSan checks not compiled in with BOOMSENSE_SANITIZE (comma-separated)")
option(BOOMSENSE_TSAN "Build with ThreadSanitizer (preset tsan: the client's threads)" OFF)
option(BOOMSENSE_FIRMWARE_ONLY "Cross-build the firmware image only" OFF)
option(BOOMSENSE_BUILD_TESTS "Build the test suite" ON)
option(BOOMSENSE_BUILD_BENCH "Build the benchmarks (bench/)" ON)
option(BOOMSENSE_UNITY_TOOL "Compile the boomsense tool's files in two units (the CI presets: a cold build's time)" OFF)
# The live tests' simulator is test equipment, not under test: the tsan
# preset may run an optimised `boomsense` of another build (scripts/test.sh
# passes the ci preset's) instead of building its own under TSan.
set(BOOMSENSE_SIM_EXECUTABLE "" CACHE FILEPATH "A boomsense binary of another build to run as the live tests' simulator")
if(BOOMSENSE_SIM_EXECUTABLE AND NOT EXISTS "${BOOMSENSE_SIM_EXECUTABLE}")
  message(FATAL_ERROR "BOOMSENSE_SIM_EXECUTABLE: ${BOOMSENSE_SIM_EXECUTABLE} does not exist")
endif()
option(BOOMSENSE_FUZZ "Build the fuzz targets (fuzz/) as libFuzzer binaries (clang; the fuzz preset)" OFF)

include(cmake/Warnings.cmake)
include(cmake/Subdirectories.cmake)

if(BOOMSENSE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  if(BOOMSENSE_UBSAN_SKIP)
    if(NOT BOOMSENSE_UBSAN_SKIP MATCHES "^[a-z-]+(,[a-z-]+)*$")
      message(FATAL_ERROR "BOOMSENSE_UBSAN_SKIP: '${BOOMSENSE_UBSAN_SKIP}' is not a comma-separated list of UBSan check names")
    endif()
    add_compile_options(-fno-sanitize=${BOOMSENSE_UBSAN_SKIP})
  endif()
endif()
if(BOOMSENSE_TSAN)
  if(BOOMSENSE_SANITIZE)
    message(FATAL_ERROR "BOOMSENSE_TSAN and BOOMSENSE_SANITIZE cannot be combined (ThreadSanitizer excludes ASan)")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

# libFuzzer: every library gets the coverage instrumentation and the
# sanitizers, so the fuzzer sees into the parsers; fuzz/ links the fuzzer's
# main into its targets only.
if(BOOMSENSE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "BOOMSENSE_FUZZ needs clang (the fuzz preset); gcc builds replay the corpora instead")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(BOOMSENSE_FIRMWARE_ONLY)
  add_subdirectory(protocol)
  add_subdirectory(firmware)
  return()
endif()

include(cmake/Dependencies.cmake)

if(BOOMSENSE_BUILD_TESTS OR BOOMSENSE_FUZZ)
  enable_testing()
endif()

# Libraries first (dependencies point one way: protocol <- everything else),
# then the programs. Folders are added when present so a module can grow its
# own CMakeLists.txt without touching this file.
set(BOOMSENSE_MODULES
  protocol
  crane
  can
  firmware
  estimator
  calibration_files
  sim
  report
  offline
  cli
  daemon
  server
  client
  tools
  bench)
if(NOT BOOMSENSE_BUILD_BENCH)
  list(REMOVE_ITEM BOOMSENSE_MODULES bench)
endif()
foreach(module IN LISTS BOOMSENSE_MODULES)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()

if(BOOMSENSE_BUILD_TESTS)
  add_subdirectory(test)
endif()

# What the tsan test preset runs (the live tests: the page server's and the
# terminal view's threads beside the client's loop), so CI builds these and
# not the whole tree under ThreadSanitizer. boomsense is the live simulator.
if(BOOMSENSE_TSAN AND BOOMSENSE_BUILD_TESTS)
  add_custom_target(tsan_targets)
  add_dependencies(tsan_targets boomsense-client boomsense-server test_live)
  if(NOT BOOMSENSE_SIM_EXECUTABLE)
    add_dependencies(tsan_targets boomsense)
  endif()
endif()
# Fuzz targets: libFuzzer binaries in the fuzz preset, replay drivers over
# the committed corpora in every other build (docs/fuzzing.md).
if(BOOMSENSE_BUILD_TESTS OR BOOMSENSE_FUZZ)
  add_subdirectory(fuzz)
endif()
