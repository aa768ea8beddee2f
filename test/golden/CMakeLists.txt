# The golden replay: a committed recording of the simulator's crane and its
# reviewed A.csv / E.csv (golden_replay_test.cpp says how to regenerate them).
boomsense_add_test(test_golden_replay
  SOURCES golden_replay_test.cpp
  LIBS boomsense::offline)
target_compile_definitions(test_golden_replay PRIVATE BOOMSENSE_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
                                                      BOOMSENSE_CRANE_TOML="${PROJECT_SOURCE_DIR}/config/crane.toml")

# The live model (LiveEstimator) on the same recording: the same outputs as
# the replay's reviewed files (issue 25, item 4).
boomsense_add_test(test_golden_live
  SOURCES live_replay_test.cpp
  LIBS boomsense::live_model boomsense::can)
target_compile_definitions(test_golden_live PRIVATE BOOMSENSE_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
                                                    BOOMSENSE_CRANE_TOML="${PROJECT_SOURCE_DIR}/config/crane.toml")

# The whole Pipeline saved and restored mid-recording (issue 25, item 3).
boomsense_add_test(test_pipeline_resume
  SOURCES resume_test.cpp
  LIBS boomsense::offline boomsense::can)
target_compile_definitions(test_pipeline_resume PRIVATE BOOMSENSE_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
                                                        BOOMSENSE_CRANE_TOML="${PROJECT_SOURCE_DIR}/config/crane.toml")
