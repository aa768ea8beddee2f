# The offline tool. Each subcommand is one cmd_*.cpp (helpers shared by
# several subcommands live in other .cpp files here) that registers itself
# (command_registry.hpp), so adding one touches no shared file. The sources are
# compiled into the executable itself (not a static library) so that no
# registration is dropped by the linker. A subcommand's libraries are listed
# in BOOMSENSE_TOOL_LIBS by the module that provides them (see
# boomsense_tool_link below) or here.
file(GLOB command_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(boomsense ${command_sources})
target_include_directories(boomsense PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
get_property(tool_libs GLOBAL PROPERTY BOOMSENSE_TOOL_LIBS)
target_link_libraries(boomsense PRIVATE CLI11::CLI11 boomsense::cli fmt::fmt boomsense::protocol boomsense::recording ${tool_libs} boomsense_warnings)
set_target_properties(boomsense PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# Every file here includes CLI11, whose inline code is compiled again in each
# (about 15 of a file's 23 s under ASan): the CI presets compile them in two
# units instead of twelve (docs/performance.md, suite time). Names in the
# files' anonymous namespaces must therefore differ from file to file.
if(BOOMSENSE_UNITY_TOOL)
  set_target_properties(boomsense PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 6)
endif()
