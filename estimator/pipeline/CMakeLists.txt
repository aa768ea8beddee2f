# The estimator pipeline shared by boomsense-client (live) and the offline
# tool: I/O-free (rows in, outputs out, time from the rows). Its calibration
# files are calibration_files/.
add_library(boomsense_pipeline STATIC src/pipeline.cpp src/unit_front_end.cpp src/joint_rate.cpp src/stillness.cpp src/output_grid.cpp)
target_include_directories(boomsense_pipeline PUBLIC include)
target_link_libraries(boomsense_pipeline
  PUBLIC boomsense::attitude boomsense::calibration boomsense::crane boomsense::impacts boomsense::pose
         boomsense::timing boomsense::recording
  PRIVATE boomsense_warnings)
add_library(boomsense::pipeline ALIAS boomsense_pipeline)

boomsense_tool_link(boomsense::pipeline boomsense::can)
