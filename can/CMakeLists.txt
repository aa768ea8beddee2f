# The CAN reference as a wire format, beside protocol/: candump logs, J1939
# identifiers, the J1939-21 transport protocol, the ECU's reference message
# (INTERFACES section 3) decoded straight into crane::JointReference, and the
# receive filters it needs. Purely reactive: frames in, time as an argument,
# no sockets, no clock.
add_library(boomsense_can STATIC
  src/candump.cpp
  src/j1939.cpp
  src/transport.cpp
  src/reference.cpp
  src/filter.cpp
  src/pose_output.cpp
  src/standard_output.cpp)
target_include_directories(boomsense_can PUBLIC include)
target_link_libraries(boomsense_can PUBLIC boomsense::crane boomsense::protocol PRIVATE boomsense_warnings tomlplusplus::tomlplusplus)
add_library(boomsense::can ALIAS boomsense_can)

# The SocketCAN adapter (CAN_RAW sockets): a thin separate target, linked by
# the live client only.
add_library(boomsense_socketcan STATIC socketcan/socketcan.cpp)
target_include_directories(boomsense_socketcan PUBLIC socketcan/include)
target_link_libraries(boomsense_socketcan PUBLIC boomsense::can PRIVATE boomsense_warnings)
add_library(boomsense::socketcan ALIAS boomsense_socketcan)
