# DCM-based attitude EKF (Hyyti & Visala 2015), design document section 4.2.
add_library(boomsense_attitude STATIC src/dcm_ekf.cpp src/saturation_model.cpp)
target_include_directories(boomsense_attitude PUBLIC include)
target_link_libraries(boomsense_attitude PUBLIC Eigen3::Eigen PRIVATE boomsense_warnings)
# The per-sample path is small fixed-size Eigen algebra: -O3 lets the
# compiler unroll and vectorise it (docs/performance.md, attitude).
# In Debug (the sanitizer presets) -O1: Eigen at -O0 is some 50x slower and
# the attitude tests run hundreds of thousands of samples.
if(CMAKE_BUILD_TYPE MATCHES "Rel")
  target_compile_options(boomsense_attitude PRIVATE -O3)
elseif(CMAKE_BUILD_TYPE STREQUAL "Debug")
  target_compile_options(boomsense_attitude PRIVATE -O1)
endif()
add_library(boomsense::attitude ALIAS boomsense_attitude)
