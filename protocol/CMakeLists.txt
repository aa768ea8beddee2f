# Frame codec and datagram: freestanding, shared with the firmware.
add_library(boomsense_protocol STATIC src/frame.cpp src/datagram.cpp)
target_include_directories(boomsense_protocol PUBLIC include)
target_link_libraries(boomsense_protocol PRIVATE boomsense_warnings)
add_library(boomsense::protocol ALIAS boomsense_protocol)

if(NOT BOOMSENSE_FIRMWARE_ONLY)
  # The TSV recording and the shared file helpers (files.hpp): host only.
  add_library(boomsense_recording STATIC src/recording.cpp src/files.cpp)
  target_link_libraries(boomsense_recording PUBLIC boomsense_protocol PRIVATE boomsense_warnings)
  add_library(boomsense::recording ALIAS boomsense_recording)
endif()
