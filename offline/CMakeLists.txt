# The offline tool's library: the files and workflows of `boomsense replay`,
# `calib pose`, `calib impacts` and `report`, so that tools/boomsense keeps
# only argument parsing and printing. It may read and write files (the
# recording, CAN logs, CSVs, the report's folder); the pipeline it drives
# (estimator/pipeline) stays free of I/O.
add_library(boomsense_offline STATIC
  src/csv_table.cpp
  src/csv_files.cpp
  src/replay.cpp
  src/replay_csv.cpp
  src/pose_drive.cpp
  src/pose_heldout.cpp
  src/pose_flow.cpp
  src/pose_levels.cpp
  src/session_rezero.cpp
  src/drive_parts.cpp
  src/impact_session.cpp
  src/report_files.cpp)
target_include_directories(boomsense_offline PUBLIC include)
target_link_libraries(boomsense_offline
  PUBLIC boomsense::pipeline boomsense::calibration_files boomsense::can boomsense::report boomsense::recording
         boomsense::timing
  PRIVATE boomsense_warnings)
add_library(boomsense::offline ALIAS boomsense_offline)
boomsense_tool_link(boomsense::offline)

# The CSV files of `boomsense attitude` (reader and writer), apart from the
# offline library so that the attitude benchmarks link the filter and this only.
add_library(boomsense_attitude_csv STATIC src/attitude_csv.cpp)
target_include_directories(boomsense_attitude_csv PUBLIC include)
target_link_libraries(boomsense_attitude_csv PUBLIC boomsense::attitude PRIVATE boomsense_warnings)
add_library(boomsense::attitude_csv ALIAS boomsense_attitude_csv)
boomsense_tool_link(boomsense::attitude_csv)
