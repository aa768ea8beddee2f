# The estimator pipeline shared by boomsense-client (live) and the offline
# tool. boomsense::pipeline is I/O-free (rows in, outputs out, time from the
# rows); boomsense::pipeline_files reads and writes its calibration files
# (pose.json, impacts.json) and loads everything a Pipeline is built from.
add_library(boomsense_pipeline STATIC src/pipeline.cpp src/joint_rate.cpp src/stillness.cpp src/output_grid.cpp)
target_include_directories(boomsense_pipeline PUBLIC include)
target_link_libraries(boomsense_pipeline
  PUBLIC boomsense::attitude boomsense::calibration boomsense::crane boomsense::impacts boomsense::pose
         boomsense::timing boomsense::recording
  PRIVATE boomsense_warnings)
add_library(boomsense::pipeline ALIAS boomsense_pipeline)

add_library(boomsense_pipeline_files STATIC src/calibration_files.cpp)
target_link_libraries(boomsense_pipeline_files
  PUBLIC boomsense::pipeline
  PRIVATE nlohmann_json::nlohmann_json boomsense_warnings)
add_library(boomsense::pipeline_files ALIAS boomsense_pipeline_files)
boomsense_tool_link(boomsense::pipeline boomsense::pipeline_files boomsense::can)
