# Every dependency comes from a Debian 12 package (scripts/install-deps.sh).
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(fmt REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)
# MQTT telemetry of the client (Debian libmosquitto-dev).
pkg_check_modules(MOSQUITTO REQUIRED IMPORTED_TARGET libmosquitto)
# sd_notify for the daemons' systemd supervision (Debian libsystemd-dev).
pkg_check_modules(LIBSYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
find_package(tomlplusplus REQUIRED)
# Sparkplug B payloads of the client's MQTT channel (Debian libprotobuf-dev,
# protobuf-compiler): the schema is client/proto/sparkplug_b.proto.
find_package(Protobuf REQUIRED)
if(BOOMSENSE_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # The USB test bed of test/flasher/umockdev (Debian umockdev, libumockdev-dev).
  pkg_check_modules(UMOCKDEV REQUIRED IMPORTED_TARGET umockdev-1.0)
endif()
