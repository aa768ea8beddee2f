# IMU package firmware: the portable core (freestanding C++), the simulated
# MPU-6050, and per target: QEMU Cortex-M4 image,
# Teensy 3.2 image (cross-builds: BOOMSENSE_FIRMWARE_ONLY with
# BOOMSENSE_FIRMWARE_BOARD), and the flasher (host only). The virtual
# package that runs the core on the host is a tool: tools/virtual-imu.

# Freestanding rules are enforced on the host build too, so a heap, throw or
# typeid in the core fails every build, not only the cross-build.
set(BOOMSENSE_FREESTANDING_FLAGS -fno-exceptions -fno-rtti)

# The firmware's version (core/include/boomsense/firmware/version.hpp),
# generated at every build: boomsense_fw_version.h for the compiler and
# bin/firmware.version for the tests. Empty: PROJECT_VERSION+g<commit>.
set(BOOMSENSE_FW_VERSION "" CACHE STRING "Firmware version string (empty: the project version and the git commit)")
set(BOOMSENSE_FW_VERSION_DIR ${CMAKE_BINARY_DIR}/firmware_version)
add_custom_target(boomsense_firmware_version
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DPROJECT_VERSION=${PROJECT_VERSION}
          "-DVERSION=${BOOMSENSE_FW_VERSION}" -DHEADER=${BOOMSENSE_FW_VERSION_DIR}/boomsense_fw_version.h
          -DTEXT=${CMAKE_BINARY_DIR}/bin/firmware.version -P ${CMAKE_CURRENT_SOURCE_DIR}/version.cmake
  BYPRODUCTS ${BOOMSENSE_FW_VERSION_DIR}/boomsense_fw_version.h ${CMAKE_BINARY_DIR}/bin/firmware.version
  COMMENT "Firmware version" VERBATIM)

if(BOOMSENSE_FIRMWARE_ONLY AND BOOMSENSE_FIRMWARE_BOARD STREQUAL "teensy32")
  # The Teensy image compiles the sketch folder (core and codec included in
  # it), as Teensyduino does; the host libraries are not needed.
  set_target_properties(boomsense_protocol PROPERTIES EXCLUDE_FROM_ALL ON)
  add_subdirectory(teensy)
  return()
endif()

add_library(boomsense_firmware_core STATIC core/src/mpu6050.cpp core/src/imu_app.cpp core/src/version.cpp)
target_include_directories(boomsense_firmware_core PUBLIC core/include)
target_link_libraries(boomsense_firmware_core PUBLIC boomsense::protocol PRIVATE boomsense_warnings)
target_compile_options(boomsense_firmware_core PRIVATE ${BOOMSENSE_FREESTANDING_FLAGS})
target_include_directories(boomsense_firmware_core PRIVATE ${BOOMSENSE_FW_VERSION_DIR})
add_dependencies(boomsense_firmware_core boomsense_firmware_version)
add_library(boomsense::firmware_core ALIAS boomsense_firmware_core)

add_library(boomsense_firmware_simsensor STATIC simsensor/src/sim_mpu6050.cpp)
target_include_directories(boomsense_firmware_simsensor PUBLIC simsensor/include)
target_link_libraries(boomsense_firmware_simsensor PUBLIC boomsense_firmware_core PRIVATE boomsense_warnings)
# No -fno-rtti here on the host: its classes are derived from and called
# through in host code, and UBSan's vptr check needs their typeinfo. The
# cross-build (toolchain file) compiles it without RTTI all the same.
target_compile_options(boomsense_firmware_simsensor PRIVATE -fno-exceptions)
add_library(boomsense::firmware_simsensor ALIAS boomsense_firmware_simsensor)

if(BOOMSENSE_FIRMWARE_ONLY)
  add_subdirectory(qemu)
  return()
endif()

foreach(part flasher)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
