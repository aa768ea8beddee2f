// MPU-6050 register map (InvenSense RM-MPU-6000A-00 rev 4.2) as far as the
// firmware and the simulated sensor use it. The accelerometer offset
// registers 0x06-0x0B are not in the public register map; their layout is the
// one the I2Cdev MPU6050 library uses (signed 16 bit, high byte first).
#pragma once

#include <stdint.h>

namespace boomsense::firmware::mpu6050 {

inline constexpr uint8_t kAddress = 0x68;  // AD0 low
inline constexpr uint8_t kWhoAmIValue = 0x68;

inline constexpr uint8_t kXaOffsH = 0x06;  // XA, YA, ZA offsets: 6 bytes
inline constexpr uint8_t kSmplrtDiv = 0x19;
inline constexpr uint8_t kConfig = 0x1A;       // EXT_SYNC_SET[5:3], DLPF_CFG[2:0]
inline constexpr uint8_t kGyroConfig = 0x1B;   // FS_SEL[4:3]
inline constexpr uint8_t kAccelConfig = 0x1C;  // AFS_SEL[4:3]
inline constexpr uint8_t kIntPinCfg = 0x37;
inline constexpr uint8_t kIntEnable = 0x38;   // DATA_RDY_EN bit 0
inline constexpr uint8_t kIntStatus = 0x3A;   // DATA_RDY_INT bit 0, cleared on read
inline constexpr uint8_t kAccelXoutH = 0x3B;  // accel(6) temp(2) gyro(6): 14 bytes
inline constexpr uint8_t kPwrMgmt1 = 0x6B;    // DEVICE_RESET bit 7, SLEEP bit 6, CLKSEL[2:0]
inline constexpr uint8_t kWhoAmI = 0x75;

inline constexpr uint8_t kPwrMgmt1Reset = 0x40;  // asleep, internal 8 MHz oscillator
inline constexpr uint8_t kSleepBit = 0x40;
inline constexpr uint8_t kDeviceResetBit = 0x80;
inline constexpr uint8_t kClkPllXGyro = 0x01;
inline constexpr uint8_t kGyroFs500 = 1u << 3;        // FS_SEL = 1: +-500 deg/s, 65.5 LSB/(deg/s)
inline constexpr uint8_t kAccelFs8g = 2u << 3;        // AFS_SEL = 2: +-8 g, 4096 LSB/g
inline constexpr uint8_t kExtSyncTempOutL = 1u << 3;  // FSYNC latched into TEMP_OUT_L bit 0
inline constexpr uint8_t kDataRdyBit = 0x01;
inline constexpr uint8_t kBurstSize = 14;

}  // namespace boomsense::firmware::mpu6050
