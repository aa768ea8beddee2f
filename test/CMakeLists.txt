# One folder per module; each adds its own tests with boomsense_add_test()
# (GoogleTest) or boomsense_add_script_test() (a process-level test with the
# tools it needs: cmake/TestTools.cmake).
include(${PROJECT_SOURCE_DIR}/cmake/TestTools.cmake)
function(boomsense_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main boomsense_warnings)
  # test/support: what tests of several modules share (synthetic crane, error_message, slurp).
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/test/support)
  # gtest_discover_tests (CMake 3.25) keeps only the first entry of a list
  # given as ENVIRONMENT: unit tests get the time scale alone (they call no tool).
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit
                       ENVIRONMENT "BOOMSENSE_TIME_SCALE=${BOOMSENSE_TEST_TIME_SCALE}")
endfunction()

boomsense_add_child_directories()
