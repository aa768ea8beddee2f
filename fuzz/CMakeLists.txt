# Fuzz targets: one file per parser (docs/fuzzing.md), each with its seed
# corpus in corpus/<target>/ (reproducers of fixed bugs included).
#  * BOOMSENSE_FUZZ=ON (clang, the fuzz preset): libFuzzer binaries; ctest
#    fuzzes each for BOOMSENSE_FUZZ_SECONDS on a copy of its corpus.
#  * otherwise (gcc, every other preset): replay drivers; ctest runs each
#    target once over its corpus, so every committed input stays a test.
set(BOOMSENSE_FUZZ_SECONDS 10 CACHE STRING "Seconds ctest fuzzes each target for (fuzz preset)")
add_custom_target(fuzz_all)

# boomsense_add_fuzz_targets(NAME... LIBS LIB...): the targets of one library's parsers.
function(boomsense_add_fuzz_targets)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  foreach(name IN LISTS ARG_UNPARSED_ARGUMENTS)
    boomsense_add_fuzz_target(${name} "${ARG_LIBS}")
  endforeach()
endfunction()

function(boomsense_add_fuzz_target name libs)
  set(corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  if(BOOMSENSE_FUZZ)
    add_executable(${name} ${name}.cpp)
    target_compile_definitions(${name} PRIVATE BOOMSENSE_LIBFUZZER)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    add_test(NAME ${name}
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh $<TARGET_FILE:${name}> ${corpus}
                     ${CMAKE_CURRENT_BINARY_DIR}/work/${name} ${BOOMSENSE_FUZZ_SECONDS})
    set_tests_properties(${name} PROPERTIES LABELS fuzz TIMEOUT 300)
  else()
    add_executable(${name} ${name}.cpp replay_main.cpp)
    add_test(NAME ${name} COMMAND ${name} ${corpus})
    set_tests_properties(${name} PROPERTIES LABELS unit)
  endif()
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${libs} boomsense_warnings)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  add_dependencies(fuzz_all ${name})
endfunction()

boomsense_add_fuzz_targets(fuzz_frame_decoder fuzz_datagram LIBS boomsense::protocol)
boomsense_add_fuzz_targets(fuzz_recording LIBS boomsense::recording)
boomsense_add_fuzz_targets(fuzz_candump fuzz_j1939_transport LIBS boomsense::can)
boomsense_add_fuzz_targets(fuzz_intel_hex LIBS boomsense::flasher)
boomsense_add_fuzz_targets(fuzz_crane_toml LIBS boomsense::crane boomsense::can)
boomsense_add_fuzz_targets(fuzz_sim_toml LIBS boomsense::sim)
boomsense_add_fuzz_targets(fuzz_imu_calibration fuzz_pose_json fuzz_impacts_json LIBS boomsense::calibration_files)
boomsense_add_fuzz_targets(fuzz_http_request fuzz_sparkplug_payload LIBS boomsense::egress)
boomsense_add_fuzz_targets(fuzz_command_lines fuzz_server_toml LIBS boomsense::server)
boomsense_add_fuzz_targets(fuzz_servers_file LIBS boomsense::client)
boomsense_add_fuzz_targets(fuzz_levels_csv LIBS boomsense::offline)
target_link_libraries(fuzz_sparkplug_payload PRIVATE nlohmann_json::nlohmann_json)
