boomsense_add_test(test_protocol
  SOURCES frame_test.cpp frame_decoder_test.cpp datagram_test.cpp recording_test.cpp files_test.cpp
  LIBS boomsense::recording)
