# Diagnostics of the joint-angle work (docs/performance.md, pose). Run by hand.
add_executable(bench_pose_dump pose_dump.cpp)
target_link_libraries(bench_pose_dump PRIVATE boomsense::offline boomsense::can boomsense::cli CLI11::CLI11 boomsense_warnings)
