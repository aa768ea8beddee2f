// Firmware main loop on the simulated MPU-6050: burst reads per second and
// frames per second of virtual time at several I2C clocks and triggers, plus
// how many fault retries a missing sensor costs. Figures: docs/performance.md
// section "firmware".
//   bench_firmware_loop [--seconds S]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "boomsense/firmware/imu_app.hpp"
#include "boomsense/firmware/sim_mpu6050.hpp"

namespace {

using namespace boomsense::firmware;

struct NullSerial final : SerialOut {
  bool can_write(size_t) noexcept override { return true; }
  void write(const uint8_t*, size_t size) noexcept override { bytes += size; }
  void flush() noexcept override {}
  uint64_t bytes = 0;
};
struct NullLed final : Led {
  void set(bool) noexcept override {}
};
struct NullWatchdog final : Watchdog {
  void kick() noexcept override {}
};

void run(const char* label, uint32_t bus_hz, SampleTrigger trigger, double seconds, bool missing = false) {
  SimClock clock(0);
  NoiseMotion motion(3);
  SimMpu6050 mpu(motion, 0x12, 0x34, 0x56);
  SimI2cBus bus(clock, mpu, 0x68, SimBusSettings{bus_hz, 0});
  bus.set_missing(missing);
  NullSerial serial;
  NullLed led;
  NullWatchdog watchdog;
  ImuAppSettings settings;
  settings.trigger = trigger;
  settings.sensor.data_ready_interrupt = trigger != SampleTrigger::kPollCompare;
  ImuApp app(bus, serial, clock, led, watchdog, settings);
  const uint64_t end_us = static_cast<uint64_t>(seconds * 1e6);
  const auto t0 = std::chrono::steady_clock::now();
  while (clock.sim_now_us() < end_us) {
    app.step();
    clock.advance_us(2);  // loop overhead per iteration (Teensy 3.2 at 96 MHz: a few us)
  }
  const double host_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto& s = app.stats();
  std::printf("| %s | %u | %.0f | %.1f | %.0f | %u | %u | %.2f |\n", label, bus_hz / 1000, s.sample_reads / seconds,
              s.frames_sent / seconds, s.duplicates / seconds, s.init_attempts, bus.transactions(),
              host_s / seconds * 1e3);
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 60.0;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--seconds") == 0) seconds = std::atof(argv[i + 1]);
  }
  std::printf("virtual time per case: %.0f s\n\n", seconds);
  std::printf(
      "| case | I2C kHz | burst reads/s | frames/s | duplicates/s | init attempts | bus transactions | host ms per "
      "virtual s |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  run("poll + compare (original)", 100'000, SampleTrigger::kPollCompare, seconds);
  run("poll + compare (original)", 400'000, SampleTrigger::kPollCompare, seconds);
  run("poll + compare (original)", 1'000'000, SampleTrigger::kPollCompare, seconds);
  run("INT_STATUS data ready", 400'000, SampleTrigger::kDataReadyStatus, seconds);
  run("sensor missing (back-off)", 400'000, SampleTrigger::kPollCompare, seconds, true);
  return 0;
}
