boomsense_add_test(test_can
  SOURCES candump_test.cpp j1939_test.cpp transport_test.cpp reference_test.cpp socketcan_test.cpp pose_output_test.cpp
  LIBS boomsense::can boomsense::socketcan)

# Fuzz target (fuzz_can.cpp): a libFuzzer binary with clang and
# -DBOOMSENSE_FUZZ=ON, else a replay driver run on the committed corpus.
option(BOOMSENSE_FUZZ "Build fuzz targets with libFuzzer (clang)" OFF)
add_executable(fuzz_can fuzz_can.cpp)
target_link_libraries(fuzz_can PRIVATE boomsense::can boomsense_warnings)
if(BOOMSENSE_FUZZ AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  target_compile_definitions(fuzz_can PRIVATE BOOMSENSE_LIBFUZZER)
  target_compile_options(fuzz_can PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_can PRIVATE -fsanitize=fuzzer)
else()
  file(GLOB fuzz_corpus ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_corpus/*)
  add_test(NAME fuzz_can_corpus COMMAND fuzz_can ${fuzz_corpus})
  set_tests_properties(fuzz_can_corpus PROPERTIES LABELS unit)
endif()
