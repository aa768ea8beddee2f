add_library(boomsense_impacts STATIC src/detector.cpp src/band_detector.cpp src/locator.cpp src/locator_selection.cpp)
target_include_directories(boomsense_impacts PUBLIC include)
target_link_libraries(boomsense_impacts PUBLIC nlohmann_json::nlohmann_json PRIVATE boomsense::protocol Eigen3::Eigen boomsense_warnings)
add_library(boomsense::impacts ALIAS boomsense_impacts)
