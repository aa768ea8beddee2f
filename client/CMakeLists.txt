# boomsense-client: UDP from the servers -> deduplicated, loss-counted
# recording (INTERFACES 2) + status line; prints the servers' command
# channels. The library holds the testable parts; main.cpp is the daemon edge.
add_library(boomsense_client STATIC
  src/server_list.cpp src/sequence_tracker.cpp src/status_board.cpp
  src/recording_output.cpp src/row_ingest.cpp src/command_client.cpp src/client.cpp src/metrics.cpp)
target_include_directories(boomsense_client PUBLIC include)
target_link_libraries(boomsense_client
  PUBLIC boomsense::protocol boomsense::recording boomsense::daemon boomsense::crane boomsense::timing
  PRIVATE boomsense_warnings)
add_library(boomsense::client ALIAS boomsense_client)

# The online estimator, terminal view and page server (--calib, --live,
# --http). The page is built into the program from web/index.html.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/web/index.html BOOMSENSE_PAGE_HTML)
configure_file(src/live/page.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/live_page.cpp @ONLY)
# Sparkplug B (issue 27): C++ of client/proto/sparkplug_b.proto by protoc,
# the lite runtime, compiled without the project's warnings (generated code).
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/sparkplug_b.pb.cc ${CMAKE_CURRENT_BINARY_DIR}/sparkplug_b.pb.h
  COMMAND protobuf::protoc --cpp_out=${CMAKE_CURRENT_BINARY_DIR} -I ${CMAKE_CURRENT_SOURCE_DIR}/proto
          ${CMAKE_CURRENT_SOURCE_DIR}/proto/sparkplug_b.proto
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/proto/sparkplug_b.proto protobuf::protoc
  COMMENT "protoc sparkplug_b.proto")
add_library(boomsense_sparkplug_proto STATIC ${CMAKE_CURRENT_BINARY_DIR}/sparkplug_b.pb.cc)
target_include_directories(boomsense_sparkplug_proto SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(boomsense_sparkplug_proto PUBLIC protobuf::libprotobuf-lite)
set_target_properties(boomsense_sparkplug_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The live rooms (issue 25, docs/architecture.md):
# - the live model: the estimator pipeline fed row by row, the output
#   contract (live/estimate.hpp) and its latency; no I/O, the clock an argument;
add_library(boomsense_live_model STATIC src/live/latency_histogram.cpp src/live/live_estimator.cpp)
target_include_directories(boomsense_live_model PUBLIC include)
target_link_libraries(boomsense_live_model
  PUBLIC boomsense::pipeline boomsense::calibration_files boomsense::daemon
  PRIVATE boomsense_warnings)
add_library(boomsense::live_model ALIAS boomsense_live_model)
# - egress: each channel formats the contract at its own edge (terminal,
#   page and its HTTP/SSE server, MQTT JSON and Sparkplug B, the CAN output,
#   the metrics sections); it knows the contract's types, not the model;
add_library(boomsense_egress STATIC
  src/live/page_payload.cpp src/live/terminal_text.cpp src/live/status_json.cpp src/live/channel_metrics.cpp
  src/live/http_server.cpp src/live/terminal_view.cpp src/live/telemetry.cpp src/live/mqtt_common.cpp src/live/mqtt_publisher.cpp
  src/live/sparkplug_payload.cpp src/live/sparkplug_publisher.cpp src/live/pose_can_output.cpp
  src/live/segment_sensors.cpp)
target_include_directories(boomsense_egress PUBLIC include)
target_link_libraries(boomsense_egress
  PUBLIC boomsense::crane boomsense::can boomsense::socketcan boomsense::daemon Threads::Threads
  PRIVATE nlohmann_json::nlohmann_json fmt::fmt PkgConfig::MOSQUITTO boomsense_sparkplug_proto boomsense_warnings)
add_library(boomsense::egress ALIAS boomsense_egress)
# - the client's online side that composes them (LiveSide), with the CAN
#   reference's ingest (a growing candump file, SocketCAN) and the page.
add_library(boomsense_live STATIC
  src/live/live_side.cpp src/live/can_follower.cpp ${CMAKE_CURRENT_BINARY_DIR}/live_page.cpp)
target_include_directories(boomsense_live PUBLIC include)
target_link_libraries(boomsense_live
  PUBLIC boomsense::live_model boomsense::egress boomsense::can boomsense::socketcan boomsense::daemon
         boomsense::recording boomsense::client Threads::Threads
  PRIVATE fmt::fmt boomsense_warnings)
add_library(boomsense::live ALIAS boomsense_live)

add_executable(boomsense-client main.cpp)
target_link_libraries(boomsense-client PRIVATE boomsense::client boomsense::live boomsense::cli CLI11::CLI11 boomsense_warnings)
set_target_properties(boomsense-client PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
