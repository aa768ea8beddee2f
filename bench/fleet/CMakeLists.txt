# The fleet benchmark (issue 27): N cranes' telemetry into one broker.
add_executable(bench_fleet_publisher bench_fleet_publisher.cpp)
target_link_libraries(bench_fleet_publisher PRIVATE boomsense::egress boomsense::cli CLI11::CLI11 fmt::fmt boomsense_warnings)
set_target_properties(bench_fleet_publisher PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
