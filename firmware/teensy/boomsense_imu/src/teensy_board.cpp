// Teensy 3.2 adapter (Teensyduino). Kept thin: every decision is in the
// portable core, verified on the host and on QEMU; this file only maps the
// seams onto the board:
//   I2C bus   i2c_t3 (bundled with Teensyduino: Wire-compatible, with
//             per-call timeouts and resetBus(), which clocks SCL to free a
//             stuck slave), pins 18 (SDA) / 19 (SCL), external pull-ups
//   serial    USB Serial; a frame is written only if it fits the USB buffer;
//             the ok line again whenever a host opens the port (DTR rises)
//   clock     micros()
//   LED       pin 13
//   watchdog  none by default (see docs/firmware.md)
// Build options (-D): BOOMSENSE_I2C_HZ (default 400000),
// BOOMSENSE_FW_DATA_READY_PIN=<pin> (MPU-6050 INT wired to that pin),
// BOOMSENSE_FW_EXT_SYNC (FSYNC latched into the temperature LSB).
#include <Arduino.h>
#include <i2c_t3.h>

#include "boomsense/firmware/imu_app.hpp"
#include "teensy_board.hpp"

#ifndef BOOMSENSE_I2C_HZ
#define BOOMSENSE_I2C_HZ 400000
#endif

namespace boomsense::teensy {
namespace {

using namespace boomsense::firmware;

class TeensyI2c final : public I2cBus {
 public:
  // Interrupt-driven transfers (I2C_OP_MODE_ISR, i2c_t3's default, named
  // here because its DMA mode would allocate: see operator new below).
  void begin() { Wire.begin(I2C_MASTER, 0x00, I2C_PINS_18_19, I2C_PULLUP_EXT, BOOMSENSE_I2C_HZ, I2C_OP_MODE_ISR); }
  I2cStatus write_read(uint8_t address, const uint8_t* tx, size_t tx_size, uint8_t* rx, size_t rx_size,
                       uint32_t timeout_us) noexcept override {
    Wire.beginTransmission(address);
    for (size_t i = 0; i < tx_size; ++i) Wire.write(tx[i]);
    const uint8_t end = Wire.endTransmission(rx_size > 0 ? I2C_NOSTOP : I2C_STOP, timeout_us);
    if (end != 0) return status_of(end);
    if (rx_size == 0) return I2cStatus::kOk;
    const size_t got = Wire.requestFrom(address, rx_size, I2C_STOP, timeout_us);
    if (got != rx_size) return Wire.getError() == 2 ? I2cStatus::kNack : I2cStatus::kTimeout;
    for (size_t i = 0; i < rx_size; ++i) rx[i] = static_cast<uint8_t>(Wire.readByte());
    return I2cStatus::kOk;
  }
  bool recover() noexcept override {
    Wire.resetBus();  // up to 9 SCL pulses and a STOP
    return digitalRead(18) == HIGH;
  }

 private:
  // endTransmission: 1 data too long, 2 address NACK, 3 data NACK, 4 other (timeout, arbitration lost).
  static I2cStatus status_of(uint8_t code) {
    if (code == 2 || code == 3) return I2cStatus::kNack;
    return digitalRead(18) == LOW ? I2cStatus::kBusStuck : I2cStatus::kTimeout;
  }
};

class UsbSerialOut final : public SerialOut {
 public:
  bool can_write(size_t size) noexcept override { return Serial.availableForWrite() >= static_cast<int>(size); }
  void write(const uint8_t* data, size_t size) noexcept override { Serial.write(data, size); }
  // send_now: the frame leaves in the next USB packet instead of waiting for
  // the buffer to fill (the original program's flush).
  void flush() noexcept override { Serial.send_now(); }
};

class MicrosClockImpl final : public MicrosClock {
 public:
  uint32_t now_us() noexcept override { return micros(); }
};

class Pin13Led final : public Led {
 public:
  void set(bool on) noexcept override { digitalWrite(13, on ? HIGH : LOW); }
};

class NoWatchdog final : public Watchdog {
 public:
  void kick() noexcept override {}
};

#if defined(BOOMSENSE_FW_DATA_READY_PIN)
volatile bool g_data_ready = false;
void on_data_ready() { g_data_ready = true; }
class InterruptDataReady final : public DataReadyPin {
 public:
  bool take() noexcept override {
    noInterrupts();
    const bool ready = g_data_ready;
    g_data_ready = false;
    interrupts();
    return ready;
  }
};
InterruptDataReady g_data_ready_pin;
#endif

ImuAppSettings settings() {
  ImuAppSettings s;
#if defined(BOOMSENSE_FW_DATA_READY_PIN)
  s.use_trigger(SampleTrigger::kDataReadyPin);
#endif
#if defined(BOOMSENSE_FW_EXT_SYNC)
  s.sensor.external_sync = true;
#endif
  return s;
}

TeensyI2c g_bus;
UsbSerialOut g_serial;
MicrosClockImpl g_clock;
Pin13Led g_led;
NoWatchdog g_watchdog;
#if defined(BOOMSENSE_FW_DATA_READY_PIN)
ImuApp g_app(g_bus, g_serial, g_clock, g_led, g_watchdog, settings(), &g_data_ready_pin);
#else
ImuApp g_app(g_bus, g_serial, g_clock, g_led, g_watchdog, settings());
#endif

}  // namespace

void setup() {
  pinMode(13, OUTPUT);
  digitalWrite(13, HIGH);  // on: the program runs (design document 3.3.1)
  Serial.begin(115200);    // USB serial: the rate is ignored
  g_bus.begin();
#if defined(BOOMSENSE_FW_DATA_READY_PIN)
  pinMode(BOOMSENSE_FW_DATA_READY_PIN, INPUT);
  attachInterrupt(BOOMSENSE_FW_DATA_READY_PIN, on_data_ready, RISING);
#endif
}

void loop() {
  // A host opening the port raises DTR: the unit says again who it is
  // (serial and firmware version), since the line sent at start-up may have
  // been dropped before the host listened (boomsense flash reads it back).
  static bool dtr = false;
  const bool now = Serial.dtr() != 0;
  if (now && !dtr) g_app.announce();
  dtr = now;
  g_app.step();
}

}  // namespace boomsense::teensy

// No heap, no exit (docs/firmware.md, "What the image may not contain").
// i2c_t3 allocates a DMAChannel with new only in its DMA mode, which the
// adapter never selects, and frees it with delete; the core's new.cpp would
// bring newlib's malloc in for that. These replace new.cpp and stop the board
// (HardFault, Teensyduino's fault handler) should anything ever allocate.
void* operator new(size_t) { __builtin_trap(); }
void* operator new[](size_t) { __builtin_trap(); }
void operator delete(void*) noexcept { __builtin_trap(); }
void operator delete[](void*) noexcept { __builtin_trap(); }
void operator delete(void*, size_t) noexcept { __builtin_trap(); }
void operator delete[](void*, size_t) noexcept { __builtin_trap(); }

// Static objects' destructors (i2c_t3's Wire) are registered at start-up for
// exit(), which never comes: main() never returns. Registering nothing keeps
// newlib's exit machinery (and its malloc) out of the image.
extern "C" int __aeabi_atexit(void*, void (*)(void*), void*) { return 0; }
