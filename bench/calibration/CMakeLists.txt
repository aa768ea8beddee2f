# Accuracy and speed of the IMU calibration on synthetic sessions with known
# truth (docs/performance.md, "## calibration"). Run by hand.
add_executable(bench_calibration bench_calibration.cpp ${PROJECT_SOURCE_DIR}/test/calibration/synthetic_session.cpp)
target_include_directories(bench_calibration PRIVATE ${PROJECT_SOURCE_DIR}/test/calibration)
target_link_libraries(bench_calibration PRIVATE boomsense::calibration boomsense::calibration_files boomsense::cli CLI11::CLI11 boomsense_warnings)

add_executable(bench_calibration_sim_truth compare_sim_truth.cpp)
target_link_libraries(bench_calibration_sim_truth PRIVATE boomsense::calibration_files Eigen3::Eigen nlohmann_json::nlohmann_json boomsense_warnings)
