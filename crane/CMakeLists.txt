# Crane geometry (DH Tables 1-2 of the design document, ../shared/INTERFACES.md
# section 4), forward kinematics, centre-line positions, crane TOML, the joint
# reference type and its interpolation (joint_reference.hpp).
add_library(boomsense_crane STATIC src/kinematics.cpp src/config.cpp src/joint_reference.cpp)
target_include_directories(boomsense_crane PUBLIC include)
target_link_libraries(boomsense_crane PUBLIC Eigen3::Eigen boomsense::recording PRIVATE tomlplusplus::tomlplusplus boomsense_warnings)
add_library(boomsense::crane ALIAS boomsense_crane)
# The simulator evaluates these kinematics several times per simulated
# sample; under the sanitizers (Debug) Eigen at -O0 makes that tens of times
# slower. -O1 keeps ASan's and UBSan's checks and the debug info.
if(CMAKE_BUILD_TYPE STREQUAL "Debug")
  target_compile_options(boomsense_crane PRIVATE -O1)
endif()
