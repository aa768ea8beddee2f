// What the two MQTT publishers (JSON topics, Sparkplug B) share inside the
// live library: libmosquitto's set-up, its texts made clauses of ours.
#pragma once

#include <mosquitto.h>

#include <string>
#include <string_view>

#include "boomsense/live/mqtt_publisher.hpp"

namespace boomsense::live::detail {

void lib_init();
// A library's message as a clause of ours: no trailing '.', no "Connection Refused: ".
std::string clause(std::string text);
// Why mosquitto_connect failed, read at once (errno is the failed call's).
std::string connect_problem(int rc, int err, const std::string& host);
// MQTT 3.1.1, the will (QoS 1), user and password, TLS; the problem, or empty.
std::string configure(mosquitto* mosq, const MqttSettings& st, const std::string& will_topic,
                      std::string_view will_payload, bool will_retain);

}  // namespace boomsense::live::detail
