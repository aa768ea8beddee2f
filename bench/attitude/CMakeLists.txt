# Speed of the attitude EKF on recorded CSV files (run by bench/attitude/run_broad.sh).
add_executable(attitude_speed attitude_speed.cpp)
target_link_libraries(attitude_speed PRIVATE boomsense::attitude_csv boomsense::cli CLI11::CLI11 boomsense_warnings)
set_target_properties(attitude_speed PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# Inclination RMSE on BROAD for several parameter sets in one process (exploration).
add_executable(attitude_eval attitude_eval.cpp)
target_link_libraries(attitude_eval PRIVATE boomsense::attitude_csv boomsense::cli CLI11::CLI11 boomsense_warnings)
set_target_properties(attitude_eval PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
