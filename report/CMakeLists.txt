# Evaluation of estimator outputs against references (design document section
# 5: Figures 10-14, Table 3), a small SVG writer for the figures and the
# report document built from them. Pure maths and text: inputs are vectors,
# outputs strings; files are read and written by offline/.
add_library(boomsense_report STATIC src/evaluation.cpp src/svg.cpp src/document.cpp)
target_include_directories(boomsense_report PUBLIC include)
target_link_libraries(boomsense_report PUBLIC boomsense::timing boomsense::crane PRIVATE boomsense_warnings)
add_library(boomsense::report ALIAS boomsense_report)
boomsense_tool_link(boomsense::report)
