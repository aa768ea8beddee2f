boomsense_add_test(test_can
  SOURCES candump_test.cpp j1939_test.cpp transport_test.cpp reference_test.cpp socketcan_test.cpp pose_output_test.cpp
          standard_output_test.cpp
  LIBS boomsense::can boomsense::socketcan)
# The candump and J1939 transport fuzz targets are in fuzz/ (docs/fuzzing.md).
