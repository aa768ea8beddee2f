boomsense_add_test(test_timing
  SOURCES counter_unwrap_test.cpp clock_aligner_test.cpp error_stats_test.cpp path_delay_test.cpp golden_test.cpp
  LIBS boomsense::timing)
target_compile_definitions(test_timing PRIVATE BOOMSENSE_TIMING_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")
