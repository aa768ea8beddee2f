# The virtual IMU package, a tool (not firmware): the firmware core
# (firmware/core, the simulated MPU-6050 of firmware/simsensor) run on the
# host behind a pty or stdout, with a fault schedule and the crane simulator
# as its motion; the library (pty, faults, simulator adapter) and the
# boomsense-virtual-imu executable.
add_library(boomsense_virtual_imu STATIC src/virtual_package.cpp)
target_include_directories(boomsense_virtual_imu PUBLIC include ${PROJECT_SOURCE_DIR}/sim/include)
target_link_libraries(boomsense_virtual_imu PUBLIC boomsense::firmware_simsensor PRIVATE boomsense_warnings)
add_library(boomsense::virtual_imu ALIAS boomsense_virtual_imu)

add_executable(boomsense-virtual-imu main.cpp)
target_link_libraries(boomsense-virtual-imu PRIVATE boomsense::virtual_imu CLI11::CLI11 boomsense::cli boomsense_warnings)
# --motion sim: the crane simulator's truth drives the simulated sensor.
if(EXISTS ${PROJECT_SOURCE_DIR}/sim/CMakeLists.txt)
  target_link_libraries(boomsense-virtual-imu PRIVATE boomsense::sim)
  target_compile_definitions(boomsense-virtual-imu PRIVATE BOOMSENSE_HAVE_SIM)
endif()
set_target_properties(boomsense-virtual-imu PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
