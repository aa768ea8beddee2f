# The calibration directory's files (docs/calibration.md, docs/pipeline.md):
# the IMU calibrations (imu-<serial>.json), pose.json and impacts.json, and
# everything a Pipeline is built from. The estimator libraries open no files;
# the tools and the client load their calibrations here.
add_library(boomsense_calibration_files STATIC src/imu_calibration_file.cpp src/calibration_files.cpp)
target_include_directories(boomsense_calibration_files PUBLIC include)
target_link_libraries(boomsense_calibration_files
  PUBLIC boomsense::pipeline boomsense::calibration
  PRIVATE nlohmann_json::nlohmann_json boomsense_warnings)
add_library(boomsense::calibration_files ALIAS boomsense_calibration_files)
boomsense_tool_link(boomsense::calibration_files)
