boomsense_add_test(test_offline
  SOURCES csv_table_test.cpp replay_test.cpp replay_csv_test.cpp pose_calibration_test.cpp session_rezero_test.cpp
  LIBS boomsense::offline)
