# Clock-alignment accuracy on synthetic clocks (docs/performance.md, ## timing).
add_executable(bench_timing_alignment alignment_bench.cpp)
target_include_directories(bench_timing_alignment PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../test/timing)
target_link_libraries(bench_timing_alignment PRIVATE boomsense::timing boomsense_warnings)

# The same on a simulator recording (recording.tsv + units.json of `boomsense sim`).
add_executable(bench_timing_recording recording_bench.cpp)
target_link_libraries(bench_timing_recording PRIVATE boomsense::timing boomsense::recording nlohmann_json::nlohmann_json boomsense_warnings)

# Units on different network paths aligned with the client's `# path` lines
# (bench/timing/path_bench.py runs the chain and this on its recording).
add_executable(bench_timing_paths path_alignment.cpp)
target_link_libraries(bench_timing_paths PRIVATE boomsense::timing boomsense::recording boomsense_warnings)
