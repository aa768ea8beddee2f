# The synthetic session generator is shared with bench/calibration.
add_library(boomsense_calibration_synth STATIC synthetic_session.cpp)
target_include_directories(boomsense_calibration_synth PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(boomsense_calibration_synth PUBLIC boomsense::calibration PRIVATE boomsense_warnings)

boomsense_add_test(test_calibration
  SOURCES preprocess_test.cpp imu_calibration_test.cpp fit_test.cpp
  LIBS boomsense_calibration_synth boomsense::calibration boomsense::calibration_files)

# Process level: the real `boomsense calib imu` on real files.
add_executable(test_calib_imu_cli calib_imu_cli_test.cpp)
target_link_libraries(test_calib_imu_cli PRIVATE boomsense_calibration_synth boomsense::calibration_files GTest::gtest GTest::gtest_main boomsense_warnings)
target_compile_definitions(test_calib_imu_cli PRIVATE BOOMSENSE_TOOL="$<TARGET_FILE:boomsense>")
add_dependencies(test_calib_imu_cli boomsense)
boomsense_add_script_test(NAME test_calib_imu_cli TIMEOUT 300 COMMAND test_calib_imu_cli)
