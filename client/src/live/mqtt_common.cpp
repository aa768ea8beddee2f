#include "mqtt_common.hpp"

#include <poll.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include <fmt/format.h>

#include "boomsense/daemon/log.hpp"

namespace boomsense::live::detail {
namespace {

constexpr auto kConnackTimeout = std::chrono::seconds(5);

void on_connect(mosquitto*, void* obj, int rc) {
  auto* c = static_cast<Connection*>(obj);
  if (rc == 0) {
    c->connected = true;
  } else {
    c->failed = true;
    c->failure = "refused the connection: " + clause(mosquitto_connack_string(rc));
  }
}

void on_disconnect(mosquitto*, void* obj, int rc) {
  auto* c = static_cast<Connection*>(obj);
  if (rc != 0) {
    c->failed = true;
    if (c->failure.empty()) c->failure = c->connected ? "connection lost" : "connection closed";
  }
  c->connected = false;
}

}  // namespace

void lib_init() {
  static std::once_flag once;
  std::call_once(once, [] { mosquitto_lib_init(); });
}

std::string clause(std::string text) {
  while (!text.empty() && (text.back() == '.' || text.back() == ' ')) text.pop_back();
  static constexpr std::string_view kRefused = "Connection Refused: ";
  if (text.rfind(kRefused, 0) == 0) text.erase(0, kRefused.size());
  return text;
}

std::string configure(mosquitto* mosq, const MqttSettings& st, const std::string& will_topic,
                      std::string_view will_payload, bool will_retain) {
  mosquitto_int_option(mosq, MOSQ_OPT_PROTOCOL_VERSION, MQTT_PROTOCOL_V311);
  if (mosquitto_will_set(mosq, will_topic.c_str(), static_cast<int>(will_payload.size()), will_payload.data(), 1,
                         will_retain) != MOSQ_ERR_SUCCESS)
    return "cannot set the last will";
  if (!st.username.empty() &&
      mosquitto_username_pw_set(mosq, st.username.c_str(), st.password.empty() ? nullptr : st.password.c_str()) !=
          MOSQ_ERR_SUCCESS)
    return "--mqtt-user: refused by libmosquitto";
  if (st.endpoint.tls) {
    if (st.ca_file.empty() && st.ca_path.empty()) {
      mosquitto_int_option(mosq, MOSQ_OPT_TLS_USE_OS_CERTS, 1);
    } else {
      const int rc = mosquitto_tls_set(mosq, st.ca_file.empty() ? nullptr : st.ca_file.c_str(),
                                       st.ca_path.empty() ? nullptr : st.ca_path.c_str(),
                                       st.cert_file.empty() ? nullptr : st.cert_file.c_str(),
                                       st.key_file.empty() ? nullptr : st.key_file.c_str(), nullptr);
      if (rc != MOSQ_ERR_SUCCESS) {
        std::string files;
        for (const auto& [opt, value] :
             {std::pair{"--mqtt-cafile", &st.ca_file}, std::pair{"--mqtt-capath", &st.ca_path},
              std::pair{"--mqtt-cert", &st.cert_file}, std::pair{"--mqtt-key", &st.key_file}})
          if (!value->empty()) files += fmt::format("{}{} {}", files.empty() ? "" : ", ", opt, *value);
        return fmt::format("{}: refused by libmosquitto ({}): not a readable PEM certificate or key?", files,
                           clause(mosquitto_strerror(rc)));
      }
    }
    if (st.tls_insecure) mosquitto_tls_insecure_set(mosq, true);
  }
  return {};
}

std::string broker_url(const MqttEndpoint& endpoint) {
  const bool v6 = endpoint.host.find(':') != std::string::npos;
  return fmt::format("{}://{}{}{}:{}", endpoint.tls ? "mqtts" : "mqtt", v6 ? "[" : "", endpoint.host, v6 ? "]" : "",
                     endpoint.port);
}

void warn_broker_down(const std::string& where, const std::string& reason, std::string_view dropped,
                      double retry_max_s) {
  daemon::log(daemon::LogLevel::kWarning,
              "MQTT broker {}: {}; {} are dropped and impacts kept until it is back (retrying with back-off up to "
              "{:.0f} s)",
              where, reason, dropped, retry_max_s);
}

Connection::~Connection() {
  if (mosq) mosquitto_destroy(mosq);
}

bool Connection::create(const MqttSettings& st) {
  started = Clock::now();
  mosq = mosquitto_new(st.client_id.c_str(), true, this);
  if (!mosq) return false;
  mosquitto_connect_callback_set(mosq, on_connect);
  mosquitto_disconnect_callback_set(mosq, on_disconnect);
  return true;
}

std::optional<std::string> Connection::connect(const MqttSettings& st) {
  errno = 0;
  const int rc = mosquitto_connect(mosq, st.endpoint.host.c_str(), st.endpoint.port, st.keepalive_s);
  const int err = errno;  // read at once: the failed call's
  if (rc == MOSQ_ERR_SUCCESS) return std::nullopt;
  if (rc == MOSQ_ERR_EAI) return fmt::format("cannot resolve the host name '{}'", st.endpoint.host);
  if (rc == MOSQ_ERR_ERRNO) return err != 0 ? std::string(std::strerror(err)) : std::string("cannot connect");
  return clause(mosquitto_strerror(rc));
}

std::optional<std::string> Connection::problem() const {
  if (failed) return failure;
  if (loop_rc != MOSQ_ERR_SUCCESS) return clause(mosquitto_strerror(loop_rc));
  if (!connected && Clock::now() - started > kConnackTimeout) return std::string("no answer to CONNECT within 5 s");
  return std::nullopt;
}

PublisherShared::PublisherShared() : wake_fd(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)) {
  if (wake_fd < 0) throw std::runtime_error(std::string("MQTT: eventfd: ") + std::strerror(errno));
}

PublisherShared::~PublisherShared() {
  if (wake_fd >= 0) ::close(wake_fd);
}

void PublisherShared::wake() const {
  const uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = ::write(wake_fd, &one, sizeof one);
}

void stop_publisher_thread(PublisherShared& shared, std::thread& thread, std::chrono::milliseconds budget,
                           const MqttEndpoint& endpoint) {
  std::unique_lock lock(shared.mutex);
  shared.stopping = true;
  shared.wake();
  const bool done =
      shared.finished_cv.wait_for(lock, budget + std::chrono::milliseconds(300), [&shared] { return shared.finished; });
  lock.unlock();
  if (done) {
    thread.join();
  } else {
    daemon::log(daemon::LogLevel::kWarning, "MQTT: still connecting to {}:{} at exit; not waiting for it",
                endpoint.host, endpoint.port);
    thread.detach();  // holds its own reference to the shared state
  }
}

void wait_and_service(int wake_fd, Connection* connection, Clock::time_point next_attempt) {
  mosquitto* mosq = connection != nullptr ? connection->mosq : nullptr;
  pollfd fds[2] = {{wake_fd, POLLIN, 0}, {-1, 0, 0}};
  nfds_t n = 1;
  int timeout_ms = 1000;
  if (mosq != nullptr && mosquitto_socket(mosq) >= 0) {
    fds[n++] = {mosquitto_socket(mosq), static_cast<short>(POLLIN | (mosquitto_want_write(mosq) ? POLLOUT : 0)), 0};
  } else if (connection == nullptr) {
    const auto until = std::chrono::duration_cast<std::chrono::milliseconds>(next_attempt - Clock::now());
    timeout_ms = static_cast<int>(std::clamp<int64_t>(until.count(), 0, 1000));
  }
  ::poll(fds, n, timeout_ms);
  if (fds[0].revents & POLLIN) {
    uint64_t count = 0;
    [[maybe_unused]] const ssize_t r = ::read(wake_fd, &count, sizeof count);
  }
  if (connection == nullptr) return;
  int rc = MOSQ_ERR_SUCCESS;
  if (n > 1 && (fds[1].revents & (POLLIN | POLLERR | POLLHUP))) rc = mosquitto_loop_read(mosq, 1);
  if (rc == MOSQ_ERR_SUCCESS && n > 1 && (fds[1].revents & POLLOUT)) rc = mosquitto_loop_write(mosq, 1);
  if (rc == MOSQ_ERR_SUCCESS) rc = mosquitto_loop_misc(mosq);
  if (n == 1) rc = MOSQ_ERR_NO_CONN;  // the socket is gone
  connection->loop_rc = rc;
}

}  // namespace boomsense::live::detail
