boomsense_add_test(test_sim
  SOURCES physics_test.cpp imu_timing_test.cpp session_test.cpp realism_test.cpp
  LIBS boomsense::sim boomsense::crane boomsense::recording)
target_compile_definitions(test_sim PRIVATE BOOMSENSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Process level: the real `boomsense sim` binary on real files.
if(TARGET boomsense)
  boomsense_add_script_test(NAME sim_cli TIMEOUT 300 COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/sim_cli_test.sh
           $<TARGET_FILE:boomsense> ${PROJECT_SOURCE_DIR}/config/sim.toml)
endif()
