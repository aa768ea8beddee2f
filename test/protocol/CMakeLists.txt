boomsense_add_test(test_protocol
  SOURCES frame_test.cpp frame_decoder_test.cpp datagram_test.cpp recording_test.cpp files_test.cpp
  LIBS boomsense::recording)
target_include_directories(test_protocol PRIVATE ${PROJECT_SOURCE_DIR}/test/support)
