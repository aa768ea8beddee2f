boomsense_add_test(test_crane
  SOURCES kinematics_test.cpp config_test.cpp joint_reference_test.cpp
  LIBS boomsense::crane)
target_compile_definitions(test_crane PRIVATE BOOMSENSE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
