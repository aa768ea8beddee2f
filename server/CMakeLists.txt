# boomsense-server: serial line -> checked, stamped UDP datagrams; TCP command
# channel. The library holds everything testable; main.cpp is the daemon edge
# (command line, signals, the real clock).

add_library(boomsense_server STATIC
  src/serial_line.cpp src/forwarder.cpp src/command_channel.cpp src/server.cpp)
target_include_directories(boomsense_server PUBLIC include)
target_link_libraries(boomsense_server PUBLIC boomsense::protocol boomsense::daemon PRIVATE boomsense_warnings)
add_library(boomsense::server ALIAS boomsense_server)

add_executable(boomsense-server main.cpp)
target_link_libraries(boomsense-server PRIVATE boomsense::server boomsense::cli CLI11::CLI11 tomlplusplus::tomlplusplus boomsense_warnings)
set_target_properties(boomsense-server PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
