# Cross-build for bare-metal Cortex-M4 with Debian's arm-none-eabi GCC
# (gcc-arm-none-eabi, libnewlib-arm-none-eabi). Used by the firmware-qemu
# preset (QEMU mps2-an386) and test/firmware/qemu_server_test.sh.
include(${CMAKE_CURRENT_LIST_DIR}/arm-none-eabi-gcc.cmake)

# Cortex-M4F: Thumb-2, single-precision FPU, hard-float ABI.
set(BOOMSENSE_ARM_FLAGS "-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -ffunction-sections -fdata-sections")
set(CMAKE_C_FLAGS_INIT "${BOOMSENSE_ARM_FLAGS}")
# Freestanding C++: no exceptions, no RTTI, no thread-safe statics (no OS),
# no atexit registration of destructors.
set(CMAKE_CXX_FLAGS_INIT "${BOOMSENSE_ARM_FLAGS} -fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-use-cxa-atexit")
set(CMAKE_EXE_LINKER_FLAGS_INIT "-nostartfiles --specs=nano.specs --specs=nosys.specs -Wl,--gc-sections")
