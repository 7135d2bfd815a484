#include "drivers/transport/mqtt_transport.h"

#include <mosquitto.h>

#include <algorithm>
#include <cstring>
#include <mutex>

namespace uwbfuse::drivers::transport {

namespace {

void init_library() {
  static std::once_flag once;
  std::call_once(once, [] { mosquitto_lib_init(); });
}

std::string endpoint(const MqttSettings& s) { return s.host + ":" + std::to_string(s.port); }

// A payload that is all text (printable ASCII, UTF-8 bytes, tab, CR, LF): a device line or
// recording lines, which a gateway publishes without their line end.
bool looks_like_text(const unsigned char* p, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i)
    if (p[i] < 0x20 && p[i] != '\t' && p[i] != '\r' && p[i] != '\n') return false;
  return true;
}

}  // namespace

MqttTransport::MqttTransport(MqttSettings settings, std::string text)
    : settings_(std::move(settings)), text_(std::move(text)) {
  init_library();
}

MqttTransport::~MqttTransport() { close(); }

void MqttTransport::on_connect(mosquitto*, void* self, int rc) { static_cast<MqttTransport*>(self)->connack_ = rc; }

void MqttTransport::on_subscribe(mosquitto*, void* self, int, int qos_count, const int* granted) {
  auto* t = static_cast<MqttTransport*>(self);
  t->subscribed_ = true;
  t->granted_qos_ = qos_count > 0 ? granted[0] : 0x80;
}

void MqttTransport::on_message(mosquitto*, void* self, const mosquitto_message* m) {
  auto* t = static_cast<MqttTransport*>(self);
  const auto* p = static_cast<const unsigned char*>(m->payload);
  const auto n = static_cast<std::size_t>(std::max(m->payloadlen, 0));
  const bool add_newline = n > 0 && p[n - 1] != '\n' &&
                           (t->settings_.framing == MqttFraming::Line ||
                            (t->settings_.framing == MqttFraming::Auto && looks_like_text(p, n)));
  // The loop runs only once pending_ is read out (read_some), so it holds this pass's messages.
  if (n > kMaxPayload || t->pending_.size() + n + 1 > kMaxPending) {
    ++t->dropped_;
    return;
  }
  t->pending_.append(reinterpret_cast<const char*>(p), n);
  if (add_newline) t->pending_.push_back('\n');
}

void MqttTransport::on_disconnect(mosquitto*, void* self, int rc) {
  auto* t = static_cast<MqttTransport*>(self);
  t->lost_ = true;
  t->lost_rc_ = rc;
}

template <class Done>
void MqttTransport::loop_until(Done done, std::chrono::steady_clock::time_point deadline, const char* what) {
  while (!done()) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0)
      throw TransportError("MQTT broker " + endpoint(settings_) + ": no " + what + " within " +
                           std::to_string(settings_.connect_timeout_ms) + " ms (is mosquitto running there?)");
    const int rc = mosquitto_loop(mosq_, static_cast<int>(std::min<long long>(left.count(), 100)), 1);
    if (lost_ && connack_ != 0)
      throw TransportError("MQTT broker " + endpoint(settings_) + " closed the connection before " + what);
    if (rc != MOSQ_ERR_SUCCESS) {
      if (rc == MOSQ_ERR_ERRNO)
        throw TransportError("cannot connect to MQTT broker " + endpoint(settings_) + ": " + std::strerror(errno));
      throw TransportError("MQTT broker " + endpoint(settings_) + ": " + mosquitto_strerror(rc));
    }
  }
}

void MqttTransport::open() {
  close();
  const bool persistent = settings_.qos == 1 && !settings_.client_id.empty();
  mosq_ = mosquitto_new(settings_.client_id.empty() ? nullptr : settings_.client_id.c_str(), !persistent, this);
  if (!mosq_) throw TransportError("MQTT: cannot create a client (" + std::string(std::strerror(errno)) + ")");
  // Subscribing only, but its ACKs and PUBACKs are small writes too: no Nagle delay on them.
  mosquitto_int_option(mosq_, MOSQ_OPT_TCP_NODELAY, 1);
  mosquitto_connect_callback_set(mosq_, &MqttTransport::on_connect);
  mosquitto_subscribe_callback_set(mosq_, &MqttTransport::on_subscribe);
  mosquitto_message_callback_set(mosq_, &MqttTransport::on_message);
  mosquitto_disconnect_callback_set(mosq_, &MqttTransport::on_disconnect);
  if (!settings_.username.empty())
    mosquitto_username_pw_set(mosq_, settings_.username.c_str(), settings_.password.empty() ? nullptr : settings_.password.c_str());
  connack_ = -1;
  subscribed_ = false;
  lost_ = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(settings_.connect_timeout_ms);
  // Asynchronous, so that an unreachable host costs the connect timeout, not the kernel's.
  int rc = mosquitto_connect_async(mosq_, settings_.host.c_str(), settings_.port, settings_.keepalive_s);
  if (rc == MOSQ_ERR_ERRNO) {
    const std::string why = std::strerror(errno);
    close();
    throw TransportError("cannot connect to MQTT broker " + endpoint(settings_) + ": " + why);
  }
  if (rc != MOSQ_ERR_SUCCESS) {
    close();
    throw TransportError("cannot connect to MQTT broker " + endpoint(settings_) + ": " + mosquitto_strerror(rc));
  }
  try {
    loop_until([this] { return connack_ >= 0; }, deadline, "CONNACK");
    if (connack_ != 0)
      throw TransportError("MQTT broker " + endpoint(settings_) + " refused the connection: " +
                           mosquitto_connack_string(connack_) + " (check the user, password and client_id)");
    rc = mosquitto_subscribe(mosq_, nullptr, settings_.topic.c_str(), settings_.qos);
    if (rc != MOSQ_ERR_SUCCESS)
      throw TransportError("MQTT: cannot subscribe to '" + settings_.topic + "': " + mosquitto_strerror(rc));
    loop_until([this] { return subscribed_; }, deadline, "SUBACK");
    if (granted_qos_ == 0x80)
      throw TransportError("MQTT broker " + endpoint(settings_) + " refused the subscription to '" + settings_.topic +
                           "' (check the broker's ACL for this user)");
  } catch (...) {
    close();
    throw;
  }
}

ReadResult MqttTransport::read_some(std::uint8_t* buf, std::size_t cap, std::chrono::milliseconds timeout) {
  if (!mosq_) return {ReadStatus::Failed, 0, "not connected"};
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  // What one loop pass delivered is read out before the loop runs again, so pending_ holds at
  // most one pass's messages.
  while (pending_at_ >= pending_.size()) {
    pending_.clear();
    pending_at_ = 0;
    if (lost_)
      return {ReadStatus::Failed, 0, "connection to MQTT broker " + endpoint(settings_) + " lost: " + mosquitto_strerror(lost_rc_)};
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return {ReadStatus::Timeout, 0, {}};
    const int rc = mosquitto_loop(mosq_, static_cast<int>(left.count()), 1);
    if (rc != MOSQ_ERR_SUCCESS && pending_.empty()) {
      const std::string why = rc == MOSQ_ERR_ERRNO ? std::strerror(errno) : mosquitto_strerror(rc);
      return {ReadStatus::Failed, 0, "connection to MQTT broker " + endpoint(settings_) + " lost: " + why};
    }
  }
  const std::size_t n = std::min(cap, pending_.size() - pending_at_);
  std::memcpy(buf, pending_.data() + pending_at_, n);
  pending_at_ += n;
  return {ReadStatus::Data, n, {}};
}

void MqttTransport::close() {
  if (mosq_) {
    if (connack_ == 0 && !lost_) mosquitto_disconnect(mosq_);
    mosquitto_destroy(mosq_);
    mosq_ = nullptr;
  }
  pending_.clear();
  pending_at_ = 0;
}

}  // namespace uwbfuse::drivers::transport
