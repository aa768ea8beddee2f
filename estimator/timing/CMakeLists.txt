# Device clock -> cabin clock alignment: counter unwrapping and a lower-
# envelope (minimum-delay) offset and drift estimator per unit. No I/O, no clock reads.
add_library(boomsense_timing STATIC src/counter_unwrap.cpp src/clock_aligner.cpp src/error_stats.cpp src/path_delay.cpp)
target_include_directories(boomsense_timing PUBLIC include)
target_link_libraries(boomsense_timing PUBLIC boomsense::recording PRIVATE boomsense_warnings)
add_library(boomsense::timing ALIAS boomsense_timing)
