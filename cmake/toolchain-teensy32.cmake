# Cross-build for the Teensy 3.2 (NXP MK20DX256VLH7: Cortex-M4 without FPU,
# 256 KiB flash, 64 KiB SRAM) with Debian's arm-none-eabi GCC
# (gcc-arm-none-eabi, libnewlib-arm-none-eabi). Used by the firmware-teensy
# preset; firmware/teensy/CMakeLists.txt compiles the Teensyduino core and
# i2c_t3 from BOOMSENSE_TEENSY_SDK (or BOOMSENSE_TEENSYDUINO) in the build
# folder and links boomsense_imu.elf / .hex.
#
# The flags are Teensyduino's for "Teensy 3.2 / 3.1", "USB Type: Serial",
# "CPU Speed: 96 MHz", "Optimize: Faster" (its boards.txt teensy31.*):
#   cpu      -mthumb -mcpu=cortex-m4 -fsingle-precision-constant
#   common   -ffunction-sections -fdata-sections
#   defs     -D__MK20DX256__ -DTEENSYDUINO=159 -DARDUINO=10805 -DF_CPU=96000000
#            -DUSB_SERIAL -DLAYOUT_US_ENGLISH
#   c++      -fno-exceptions -fno-rtti -felide-constructors -std=gnu++17
#   optimize -O2
#   ld       -Wl,--gc-sections,--relax --specs=nano.specs -T mk20dx256.ld
# with three differences, for our code only: -std=gnu++20 (the core and the
# codec are C++20; the Teensyduino core and i2c_t3 keep gnu++17), no
# -fsingle-precision-constant (it makes every floating constant a float,
# which is not the C++ our code is written in; the core and i2c_t3 keep it:
# BOOMSENSE_TEENSY_CORE_FLAGS), and -fno-threadsafe-statics everywhere (no
# threads: no guard calls into libstdc++). firmware/teensy/platformio.ini
# states the same. Soft float: the MK20DX256 has no FPU.
include(${CMAKE_CURRENT_LIST_DIR}/arm-none-eabi-gcc.cmake)

set(BOOMSENSE_FIRMWARE_BOARD teensy32 CACHE STRING "Firmware board: qemu (mps2-an386) or teensy32")

set(_teensy_cpu "-mthumb -mcpu=cortex-m4")
# Flags of the Teensyduino core's and i2c_t3's files only.
set(BOOMSENSE_TEENSY_CORE_FLAGS -fsingle-precision-constant)
set(_teensy_defs "-D__MK20DX256__ -DTEENSYDUINO=159 -DARDUINO=10805 -DF_CPU=96000000 -DUSB_SERIAL -DLAYOUT_US_ENGLISH")
set(CMAKE_C_FLAGS_INIT "${_teensy_cpu} -ffunction-sections -fdata-sections ${_teensy_defs}")
set(CMAKE_CXX_FLAGS_INIT
    "${_teensy_cpu} -ffunction-sections -fdata-sections ${_teensy_defs} -fno-exceptions -fno-rtti -felide-constructors -fno-threadsafe-statics")
set(CMAKE_ASM_FLAGS_INIT "${_teensy_cpu} -x assembler-with-cpp ${_teensy_defs}")
# Release is Teensyduino's default "Faster" (-O2, no -DNDEBUG; CMake's own
# Release default would be -O3); MinSizeRel (-Os) is close to its "Smallest Code".
foreach(lang C CXX)
  set(CMAKE_${lang}_FLAGS_RELEASE "-O2" CACHE STRING "Teensyduino's \"Faster\"")
endforeach()
set(CMAKE_EXE_LINKER_FLAGS_INIT "${_teensy_cpu} -Wl,--gc-sections,--relax --specs=nano.specs")
