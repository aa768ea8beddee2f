# The pipeline's parts and the Pipeline itself, constructed directly.
boomsense_add_test(test_pipeline
  SOURCES parts_test.cpp pipeline_test.cpp
  LIBS boomsense::pipeline)
# Eigen at -O0 is slow; -O1 keeps the sanitizer run short.
if(CMAKE_BUILD_TYPE STREQUAL "Debug")
  target_compile_options(test_pipeline PRIVATE -O1)
endif()

# The offline commands end to end on short simulator sessions: the pipeline
# the live client runs, fed by `boomsense replay`, `calib pose`, `calib impacts`.
# Not in the sanitizer build: there the simulated sessions alone take longer
# than the 10 min limit on 2 cores; the pipeline's parts are unit-tested
# under the sanitizers.
if(NOT BOOMSENSE_SANITIZE)
  boomsense_add_script_test(NAME integration_offline_pipeline TIMEOUT 600
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/offline_commands_test.sh $<TARGET_FILE:boomsense> ${CMAKE_SOURCE_DIR}/config)
endif()

# calib pose --levels on a fleet crane whose accelerometer refinement is
# kept: the slews' error does not change sign with the slew's direction
# (the gyros refined again against the refined accelerometers, issue 23).
if(NOT BOOMSENSE_SANITIZE)
  boomsense_add_script_test(NAME integration_levels_slews TIMEOUT 300
    COMMAND ${BOOMSENSE_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/levels_slew_test.py $<TARGET_FILE:boomsense>
            ${CMAKE_SOURCE_DIR}/config)
endif()
