// The IMU package firmware on QEMU's mps2-an386 (Cortex-M4): the real core
// and the simulated MPU-6050 (there is no I2C sensor on the board), a
// SysTick microsecond clock, the CMSDK UART0 as the serial line, the FPGA
// LEDs and the CMSDK watchdog. Addresses: ARM AN386 application note and
// QEMU hw/arm/mps2.c.
#include <stdint.h>

#include "boomsense/firmware/imu_app.hpp"
#include "boomsense/firmware/sim_mpu6050.hpp"

namespace {

using namespace boomsense::firmware;

template <typename T = uint32_t>
volatile T& reg(uint32_t address) {
  return *reinterpret_cast<volatile T*>(address);
}

// SysTick at the 25 MHz CPU clock, 1 ms period; the handler counts
// milliseconds, the current value gives the microseconds within (ARMv7-M
// ARM B3.3).
constexpr uint32_t kCpuHz = 25'000'000;
constexpr uint32_t kTicksPerMs = kCpuHz / 1000;
constexpr uint32_t kSystCsr = 0xE000E010, kSystRvr = 0xE000E014, kSystCvr = 0xE000E018;
volatile uint32_t g_ms = 0;

class SysTickClock final : public MicrosClock, public SimTimebase {
 public:
  void start() {
    reg(kSystRvr) = kTicksPerMs - 1;
    reg(kSystCvr) = 0;
    reg(kSystCsr) = 0x7;  // processor clock, interrupt, enable
  }
  uint64_t now64_us() {
    uint32_t ms = 0;
    uint32_t value = 0;
    // Re-read if the millisecond count moved while reading the counter.
    do {
      ms = g_ms;
      value = reg(kSystCvr);
    } while (ms != g_ms);
    return static_cast<uint64_t>(ms) * 1000u + (kTicksPerMs - 1 - value) / (kCpuHz / 1'000'000);
  }
  uint32_t now_us() noexcept override { return static_cast<uint32_t>(now64_us()); }
  uint64_t sim_now_us() noexcept override { return now64_us(); }
  // The simulated bus takes real (emulated) time, so the loop polls at the
  // rate a 400 kHz bus allows, as on the hardware.
  void spend_us(uint32_t us) noexcept override {
    const uint64_t end = now64_us() + us;
    while (now64_us() < end) {}
  }
};

// CMSDK APB UART0.
constexpr uint32_t kUart0 = 0x40004000;
class CmsdkUart final : public SerialOut {
 public:
  void start() {
    reg(kUart0 + 0x10) = 16;  // BAUDDIV: 25 MHz / 16 (the minimum)
    reg(kUart0 + 0x08) = 1;   // CTRL: TX enable
  }
  bool can_write(size_t) noexcept override { return (reg(kUart0 + 0x04) & 1u) == 0; }  // STATE.TXFULL
  void write(const uint8_t* data, size_t size) noexcept override {
    for (size_t i = 0; i < size; ++i) {
      // Bounded wait for the one-byte buffer: a stalled reader costs at most
      // 1000 polls per byte, then the rest of the frame is dropped.
      uint32_t spins = 0;
      while ((reg(kUart0 + 0x04) & 1u) != 0) {
        if (++spins > 1000) return;
      }
      reg(kUart0 + 0x00) = data[i];
    }
  }
  void flush() noexcept override {}
};

// FPGA IO LED register (bit 0 = LED0).
class FpgaLed final : public Led {
 public:
  void set(bool on) noexcept override { reg(0x40028000) = on ? 1u : 0u; }
};

// CMSDK watchdog: reset if not kicked within 1 s (interrupt first, reset on
// the second expiry).
constexpr uint32_t kWatchdog = 0x40008000;
class CmsdkWatchdog final : public Watchdog {
 public:
  void start() {
    reg(kWatchdog + 0xC00) = 0x1ACCE551;  // unlock
    reg(kWatchdog + 0x00) = kCpuHz / 2;   // LOAD
    reg(kWatchdog + 0x08) = 0x3;          // CTRL: INTEN | RESEN
    reg(kWatchdog + 0xC00) = 0;           // lock
  }
  void kick() noexcept override {
    reg(kWatchdog + 0xC00) = 0x1ACCE551;
    reg(kWatchdog + 0x0C) = 1;  // INTCLR: clears and reloads
    reg(kWatchdog + 0xC00) = 0;
  }
};

#ifndef BOOMSENSE_QEMU_SERIAL
#define BOOMSENSE_QEMU_SERIAL 0x0A0B0C
#endif

SysTickClock g_clock;
CmsdkUart g_uart;
FpgaLed g_led;
CmsdkWatchdog g_watchdog;
NoiseMotion g_motion(12345u);
// Offsets chosen so that equation 1 yields BOOMSENSE_QEMU_SERIAL.
SimMpu6050 g_mpu(g_motion, (BOOMSENSE_QEMU_SERIAL >> 16) & 0xFF, (BOOMSENSE_QEMU_SERIAL >> 8) & 0xFF,
                 BOOMSENSE_QEMU_SERIAL & 0xFF);
SimI2cBus g_bus(g_clock, g_mpu, 0x68);

ImuAppSettings settings() {
  ImuAppSettings s;
#if defined(BOOMSENSE_FW_DATA_READY)
  s.use_trigger(SampleTrigger::kDataReadyStatus);
#endif
  return s;
}
ImuApp g_app(g_bus, g_uart, g_clock, g_led, g_watchdog, settings());

}  // namespace

extern "C" void SysTick_Handler() { g_ms = g_ms + 1; }

extern "C" [[noreturn]] void firmware_main() {
  g_clock.start();
  g_uart.start();
  g_watchdog.start();
  for (;;) g_app.step();
}
