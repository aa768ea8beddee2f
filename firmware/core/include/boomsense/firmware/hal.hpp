// Hardware seams of the IMU package firmware: the core talks to the board
// only through these small interfaces, so the same core runs on the Teensy,
// on QEMU's Cortex-M4 and on the host against the simulated MPU-6050.
//
// Freestanding: no heap, no exceptions, no RTTI. Destructors are protected
// and non-virtual so that no deleting destructor (and no operator delete) is
// pulled into the bare-metal image.
#pragma once

#include <stddef.h>
#include <stdint.h>

namespace boomsense::firmware {

enum class I2cStatus : uint8_t {
  kOk,
  kNack,      // no acknowledge: address (sensor missing) or data byte
  kTimeout,   // the transaction did not finish within its timeout
  kBusStuck,  // SDA (or SCL) held low: the bus never became idle
};
const char* to_string(I2cStatus status) noexcept;

class I2cBus {
 public:
  // Writes tx[0, tx_size), then (repeated start) reads rx_size bytes into rx
  // when rx_size > 0. Must return within about timeout_us whatever the bus
  // does: this is what keeps a missing or stuck sensor from hanging the loop.
  virtual I2cStatus write_read(uint8_t address, const uint8_t* tx, size_t tx_size, uint8_t* rx, size_t rx_size,
                               uint32_t timeout_us) noexcept = 0;

  // Bus recovery (I2C specification UM10204 section 3.1.16): clock SCL up to
  // nine times until the slave releases SDA, then a STOP. True if the bus is
  // idle (SDA and SCL high) afterwards.
  virtual bool recover() noexcept = 0;

 protected:
  ~I2cBus() = default;
};

// The serial line to the host (Teensy USB serial, CMSDK UART, pty).
class SerialOut {
 public:
  // Room for at least `size` bytes without blocking. A frame is only written
  // whole: if there is no room it is dropped (a host that does not read must
  // never stall the loop).
  virtual bool can_write(size_t size) noexcept = 0;
  virtual void write(const uint8_t* data, size_t size) noexcept = 0;
  virtual void flush() noexcept = 0;

 protected:
  ~SerialOut() = default;
};

// Microseconds since power-on; wraps at 2^32 like the frame's counter.
class MicrosClock {
 public:
  virtual uint32_t now_us() noexcept = 0;

 protected:
  ~MicrosClock() = default;
};

class Led {
 public:
  virtual void set(bool on) noexcept = 0;

 protected:
  ~Led() = default;
};

// Kicked once per loop step; a hang anywhere (even inside a vendor driver)
// resets the board.
class Watchdog {
 public:
  virtual void kick() noexcept = 0;

 protected:
  ~Watchdog() = default;
};

// Optional: the MPU-6050 INT pin, latched by an interrupt handler. Only with
// SampleTrigger::kDataReadyPin (a breakout board that routes INT).
class DataReadyPin {
 public:
  // True once per rising edge seen since the last call.
  virtual bool take() noexcept = 0;

 protected:
  ~DataReadyPin() = default;
};

}  // namespace boomsense::firmware
