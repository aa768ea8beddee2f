add_library(boomsense_impacts STATIC src/detector.cpp src/band_detector.cpp src/locator_types.cpp
  src/design_document_locator.cpp src/wave_model.cpp src/wave_model_fit.cpp src/span2_tracker.cpp src/locator_selection.cpp)
target_include_directories(boomsense_impacts PUBLIC include)
target_link_libraries(boomsense_impacts PUBLIC nlohmann_json::nlohmann_json PRIVATE boomsense::protocol Eigen3::Eigen boomsense_warnings)
add_library(boomsense::impacts ALIAS boomsense_impacts)
