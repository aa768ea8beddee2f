// Flashing sessions: reboot into HalfKay, write, come back, verify frames;
// one unit's failure leaves the others flashed.
#include <gtest/gtest.h>

#include <map>

#include "boomsense/flasher/flash_session.hpp"
#include "fake_halfkay.hpp"
#include "hex_writer.hpp"

namespace boomsense::flasher {
namespace {

using testing::FakeClock;
using testing::FakeHalfKay;

struct FakeUnit {
  UsbUnit usb;
  std::string tty_when_serial;
  std::unique_ptr<FakeHalfKay> device;
  bool enters_bootloader = true;
  bool comes_back = true;
  size_t frames_in_verify = 2000;
  std::string version_in_verify;  // what its ok line reports after the reboot
  int bootloader_requests = 0;
};

class FakeBus final : public UsbBus, public UnitSerialLine {
 public:
  explicit FakeBus(FakeClock& clock) : clock_(clock) {}

  FakeUnit& add(const std::string& port, const std::string& tty) {
    auto& u = units_[port];
    u.usb = UsbUnit{port, kTeensySerialProductId, "12345" + port, tty};
    u.tty_when_serial = tty;
    u.device = std::make_unique<FakeHalfKay>(clock_);
    return u;
  }
  FakeUnit& unit(const std::string& port) { return units_.at(port); }

  std::vector<UsbUnit> list() override {
    std::vector<UsbUnit> out;
    for (auto& [port, u] : units_) {
      if (u.device->booted && u.usb.in_bootloader()) {
        if (!u.comes_back) continue;  // rebooted into nothing
        u.usb.product_id = kTeensySerialProductId;
        u.usb.tty = u.tty_when_serial;
      }
      out.push_back(u.usb);
    }
    return out;
  }

  std::unique_ptr<HalfKayLink> open_halfkay(const std::string& port) override {
    auto it = units_.find(port);
    if (it == units_.end() || !it->second.usb.in_bootloader()) return nullptr;
    struct Proxy final : HalfKayLink {
      explicit Proxy(FakeHalfKay& d) : device(d) {}
      ReportStatus write_report(const uint8_t* data, size_t size, uint32_t timeout_ms) override {
        return device.write_report(data, size, timeout_ms);
      }
      FakeHalfKay& device;
    };
    return std::make_unique<Proxy>(*it->second.device);
  }

  void request_bootloader(const std::string& tty) override {
    for (auto& [port, u] : units_) {
      if (u.usb.tty != tty) continue;
      ++u.bootloader_requests;
      if (u.enters_bootloader) {
        u.usb.product_id = kHalfKayProductId;
        u.usb.tty.clear();
      }
      return;
    }
    throw FlashError(tty + ": No such file or directory");
  }

  ReadBack read_back(const std::string& tty, double seconds) override {
    clock_.t_s += seconds;
    for (auto& [port, u] : units_) {
      if (u.usb.tty == tty) return ReadBack{u.frames_in_verify, u.version_in_verify};
    }
    return {};
  }

 private:
  FakeClock& clock_;
  std::map<std::string, FakeUnit> units_;
};

FlashImage image() {
  return make_flash_image(parse_intel_hex(testing::to_intel_hex({{0, testing::teensy_program(5000)}}), "fw.hex"),
                          kMk20dx256, "fw.hex");
}

// The same program carrying the version record of firmware 1.2.3.
FlashImage versioned_image() {
  std::vector<uint8_t> program = testing::teensy_program(5000);
  const std::string record = "boomsense-imu version 1.2.3";
  std::copy(record.begin(), record.end(), program.begin() + 0x900);
  program[0x900 + record.size()] = 0;
  return make_flash_image(parse_intel_hex(testing::to_intel_hex({{0, program}}), "fw.hex"), kMk20dx256, "fw.hex");
}

// Flashes the first unit on the bus without a progress callback: what most
// cases here do once they have set their units up.
UnitResult flash_first(FakeClock& clock, FakeBus& bus, const FlashImage& img, const FlashOptions& options = {}) {
  Flasher flasher(bus, bus, clock, options);
  return flasher.flash_unit(bus.list()[0], img, kMk20dx256, nullptr);
}

TEST(Flasher, GivenStreamingUnitThenRebootsWritesAndVerifiesFrames) {
  FakeClock clock;
  FakeBus bus(clock);
  bus.add("1-1.2", "/dev/ttyACM0");
  Flasher flasher(bus, bus, clock);
  const FlashImage img = image();
  size_t last_done = 0, last_total = 0;
  const UnitResult r =
      flasher.flash_unit(bus.list()[0], img, kMk20dx256, [&](const std::string& port, size_t d, size_t t) {
        EXPECT_EQ(port, "1-1.2");
        last_done = d;
        last_total = t;
      });
  EXPECT_TRUE(r.ok) << r.message;
  EXPECT_EQ(r.message, "wrote 5 blocks, back on /dev/ttyACM0, 2000 valid frames in 2.0 s");
  EXPECT_EQ(last_done, 5u);
  EXPECT_EQ(last_total, 5u);
  const FakeHalfKay& device = *bus.unit("1-1.2").device;
  EXPECT_TRUE(device.errors.empty());
  EXPECT_TRUE(device.booted);
  EXPECT_TRUE(std::equal(img.bytes.begin(), img.bytes.end(), device.flash.begin()));
  EXPECT_EQ(bus.unit("1-1.2").bootloader_requests, 1);
}

TEST(Flasher, GivenUnitAlreadyInBootloaderThenNoRebootRequest) {
  FakeClock clock;
  FakeBus bus(clock);
  auto& u = bus.add("1-3", "/dev/ttyACM1");
  u.usb.product_id = kHalfKayProductId;
  u.usb.tty.clear();
  const UnitResult r = flash_first(clock, bus, image());
  EXPECT_TRUE(r.ok) << r.message;
  EXPECT_EQ(u.bootloader_requests, 0);
}

TEST(Flasher, GivenOneUnitIgnoresTheRebootRequestThenOthersStillFlashed) {
  FakeClock clock;
  FakeBus bus(clock);
  bus.add("1-1", "/dev/ttyACM0").enters_bootloader = false;
  bus.add("1-2", "/dev/ttyACM1");
  Flasher flasher(bus, bus, clock);
  const FlashImage img = image();
  const auto units = bus.list();
  const UnitResult a = flasher.flash_unit(units[0], img, kMk20dx256, nullptr);
  const UnitResult b = flasher.flash_unit(units[1], img, kMk20dx256, nullptr);
  EXPECT_FALSE(a.ok);
  EXPECT_EQ(a.message, "did not enter the HalfKay bootloader within 5 s of the 134-baud request on /dev/ttyACM0");
  EXPECT_FALSE(bus.unit("1-1").device->erased);  // untouched
  EXPECT_TRUE(b.ok) << b.message;
}

TEST(Flasher, GivenDeviceVanishesMidWriteThenOneLineErrorAndNextUnitFine) {
  FakeClock clock;
  FakeBus bus(clock);
  bus.add("1-1", "/dev/ttyACM0").device->vanish_after = 2;
  bus.add("1-2", "/dev/ttyACM1");
  Flasher flasher(bus, bus, clock);
  const auto units = bus.list();
  const UnitResult a = flasher.flash_unit(units[0], image(), kMk20dx256, nullptr);
  EXPECT_FALSE(a.ok);
  EXPECT_EQ(a.message, "device vanished while writing block at 0x00000800");
  EXPECT_TRUE(flasher.flash_unit(units[1], image(), kMk20dx256, nullptr).ok);
}

TEST(Flasher, GivenUnitComesBackSilentThenVerifyFails) {
  FakeClock clock;
  FakeBus bus(clock);
  bus.add("1-1", "/dev/ttyACM0").frames_in_verify = 3;
  const UnitResult r = flash_first(clock, bus, image());
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.message, "came back on /dev/ttyACM0 but sent 3 valid frames in 2.0 s (expected >= 500)");
}

TEST(Flasher, GivenUnitDoesNotComeBackThenSaysSoAfterTenSeconds) {
  FakeClock clock;
  FakeBus bus(clock);
  bus.add("1-1", "/dev/ttyACM0").comes_back = false;
  const double start = clock.now_s();
  const UnitResult r = flash_first(clock, bus, image());
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.message, "wrote 5 blocks but the unit did not come back as a serial port within 10 s");
  EXPECT_LT(clock.now_s() - start, 12.0);
}

// What the result says of versions: the image's, if it carries one, against
// the one the unit reports in its ok line after the reboot, if it sends one.
struct VersionCase {
  const char* name;
  bool versioned_image;      // versioned_image() (1.2.3) or image() (none)
  const char* unit_reports;  // FakeUnit::version_in_verify
  bool verify;
  bool ok;
  const char* message;
};

class FlasherVersions : public ::testing::TestWithParam<VersionCase> {};

TEST_P(FlasherVersions, ResultNamesWhatWasWrittenAndWhatRuns) {
  const VersionCase& c = GetParam();
  FakeClock clock;
  FakeBus bus(clock);
  bus.add("1-1.2", "/dev/ttyACM0").version_in_verify = c.unit_reports;
  FlashOptions options;
  options.verify = c.verify;
  const UnitResult r = flash_first(clock, bus, c.versioned_image ? versioned_image() : image(), options);
  EXPECT_EQ(r.ok, c.ok) << r.message;
  EXPECT_EQ(r.message, c.message);
}

INSTANTIATE_TEST_SUITE_P(
    Flasher, FlasherVersions,
    ::testing::Values(
        VersionCase{"GivenImageWithVersionAndUnitReportingItThenResultNamesTheVersionRunning", true, "1.2.3", true,
                    true,
                    "wrote 5 blocks of boomsense-imu 1.2.3, back on /dev/ttyACM0 running it, 2000 valid frames in "
                    "2.0 s"},
        VersionCase{"GivenUnitComesBackRunningAnotherVersionThenFailsNamingBoth", true, "1.2.2", true, false,
                    "wrote 5 blocks of boomsense-imu 1.2.3 but the unit came back on /dev/ttyACM0 running "
                    "boomsense-imu 1.2.2"},
        VersionCase{"GivenUnitSendsNoVersionLineThenOkSayingSo", true, "", true, true,
                    "wrote 5 blocks of boomsense-imu 1.2.3, back on /dev/ttyACM0, 2000 valid frames in 2.0 s (it "
                    "sent no version line)"},
        VersionCase{"GivenImageWithoutVersionThenTheUnitsVersionIsReportedAsIs", false, "0.9", true, true,
                    "wrote 5 blocks, back on /dev/ttyACM0 running boomsense-imu 0.9, 2000 valid frames in 2.0 s"},
        VersionCase{"GivenNoVerifyThenVersionOfTheImageOnly", true, "", false, true,
                    "wrote 5 blocks of boomsense-imu 1.2.3 (not verified)"}),
    [](const ::testing::TestParamInfo<VersionCase>& param_info) { return std::string(param_info.param.name); });

std::string scan(const std::vector<std::string>& pieces) {
  OkLineScanner scanner;
  for (const std::string& p : pieces) scanner.feed(reinterpret_cast<const uint8_t*>(p.data()), p.size());
  return scanner.version();
}

TEST(OkLineScanner, GivenOkLineBetweenFramesInAnyPiecesThenFindsTheVersion) {
  std::string stream(48, '\x0D');
  stream += "boomsense-imu: ok serial 1193046 version 0.1.0+gabc\n";
  stream += std::string(24, '\x42');
  EXPECT_EQ(scan({stream}), "0.1.0+gabc");
  std::vector<std::string> bytes;
  for (char c : stream) bytes.emplace_back(1, c);
  EXPECT_EQ(scan(bytes), "0.1.0+gabc");
  EXPECT_EQ(scan({stream.substr(0, 60), stream.substr(60)}), "0.1.0+gabc");
}

TEST(OkLineScanner, GivenLinesWithoutVersionOrUnfinishedThenNothingOrTheLastComplete) {
  EXPECT_EQ(scan({"boomsense-imu: ok serial 1193046\n"}), "");  // an older firmware
  EXPECT_EQ(scan({"boomsense-imu: ok serial 1 version 1.0"}), "");  // no end of line yet
  EXPECT_EQ(scan({"boomsense-imu: fault no-ack attempt 1 retry-in-ms 50\n"}), "");
  EXPECT_EQ(scan({"boomsense-imu: ok serial 1 version 1.0\n", "boomsense-imu: ok serial 1 version 1.1\n"}), "1.1");
  // A prefix followed by more than a line's worth of binary is not an ok line.
  EXPECT_EQ(scan({"boomsense-imu: ok serial ", std::string(300, '\x01'), " version 2.0\n"}), "");
}

TEST(SharedSerialNumbers, GivenTwoUnitsWithOneSerialThenEachNamesTheOtherAndUnreadSerialsAreIgnored) {
  const std::vector<UsbUnit> units = {
      {"1-1", kTeensySerialProductId, "1234560", "/dev/ttyACM0"},
      {"1-2", kTeensySerialProductId, "1234570", "/dev/ttyACM1"},
      {"1-3", kTeensySerialProductId, "1234560", "/dev/ttyACM2"},
      {"1-4", kHalfKayProductId, "", ""},
      {"1-5", kHalfKayProductId, "", ""},
  };
  const auto shared = shared_serial_numbers(units);
  ASSERT_EQ(shared.size(), 2u);
  EXPECT_EQ(shared.at("1-1"), std::vector<std::string>{"1-3"});
  EXPECT_EQ(shared.at("1-3"), std::vector<std::string>{"1-1"});
}

}  // namespace
}  // namespace boomsense::flasher
