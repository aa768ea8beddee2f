boomsense_add_test(test_impacts SOURCES detector_test.cpp locator_test.cpp synthetic_strikes.cpp LIBS boomsense::impacts nlohmann_json::nlohmann_json)
