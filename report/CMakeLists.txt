# Evaluation of estimator outputs against references (design document section
# 5: Figures 10-14, Table 3) and a small SVG writer for the figures. Pure
# maths and text: inputs are vectors, files are read by csv_table only.
add_library(boomsense_report STATIC src/csv_table.cpp src/evaluation.cpp src/svg.cpp)
target_include_directories(boomsense_report PUBLIC include)
target_link_libraries(boomsense_report PUBLIC boomsense::timing boomsense::crane PRIVATE boomsense_warnings)
add_library(boomsense::report ALIAS boomsense_report)
boomsense_tool_link(boomsense::report)
