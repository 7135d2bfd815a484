#include "server/mqtt/mqtt_publisher.h"

#include <mosquitto.h>

#include <chrono>
#include <cstring>

#include "server/os/wall_clock.h"

namespace uwbfuse::server::mqtt {

bool valid_topic_level(const std::string& s) {
  if (s.empty() || s.size() > 256) return false;
  for (const char c : s)
    if (c == '/' || c == '+' || c == '#' || c == '\0') return false;
  return true;
}

Publisher::Publisher(PublisherOptions options) : options_(std::move(options)) {
  static std::once_flag once;
  std::call_once(once, [] { mosquitto_lib_init(); });
}

std::string Publisher::instance_topic() const {
  std::lock_guard lock(mu_);
  return instance_topic_;
}

Publisher::~Publisher() { stop(); }

std::string Publisher::instance_status(const char* state) const {
  nlohmann::json j = instance_.is_object() ? instance_ : nlohmann::json::object();
  j["state"] = state;
  j["instance"] = instance_id_;
  j["site"] = options_.site;
  j["ts"] = os::wall_clock_ms();
  return j.dump();
}

void Publisher::on_connect(mosquitto*, void* self, int rc) {
  auto* p = static_cast<Publisher*>(self);
  if (rc != 0) {
    std::lock_guard lock(p->mu_);
    p->last_error_ = std::string("broker refused the connection: ") + mosquitto_connack_string(rc);
    return;
  }
  p->connected_ = true;
  ++p->connects_;
  p->publish(p->instance_topic_, p->instance_status("online"), 1, true);
  {
    std::lock_guard lock(p->mu_);
    p->source_states_.clear();  // every source again, for a broker that lost its retained messages
  }
  p->wake_.notify_all();
}

void Publisher::on_disconnect(mosquitto*, void* self, int rc) {
  auto* p = static_cast<Publisher*>(self);
  p->connected_ = false;
  p->backlog_ = 0;  // the library discards unsent QoS 0 messages with the connection
  if (rc != 0) {
    std::lock_guard lock(p->mu_);
    p->last_error_ = std::string("connection to the broker lost: ") + mosquitto_strerror(rc) + " (reconnecting)";
  }
}

void Publisher::on_publish(mosquitto*, void* self, int) {
  auto* p = static_cast<Publisher*>(self);
  if (p->backlog_.load() > 0) --p->backlog_;
}

bool Publisher::publish(const std::string& topic, const std::string& payload, int qos, bool retain) {
  if (!mosq_ || !connected_) return false;
  ++backlog_;
  const int rc = mosquitto_publish(mosq_, nullptr, topic.c_str(), static_cast<int>(payload.size()), payload.data(), qos, retain);
  if (rc != MOSQ_ERR_SUCCESS) {
    --backlog_;
    return false;
  }
  return true;
}

void Publisher::start(const std::string& instance_id, nlohmann::json instance) {
  if (running_) return;
  {
    std::lock_guard lock(mu_);
    instance_id_ = instance_id;
    instance_ = std::move(instance);
    instance_topic_ = "uwbfuse/" + options_.site + "/instances/" + instance_id_ + "/status";
  }
  const drivers::transport::MqttSettings& b = options_.broker;
  mosq_ = mosquitto_new(b.client_id.empty() ? nullptr : b.client_id.c_str(), true, this);
  if (!mosq_) throw std::runtime_error("MQTT: cannot create a client: " + std::string(std::strerror(errno)));
  // A fix is a few hundred bytes: with Nagle's algorithm it can wait for the broker's delayed
  // ACK (40 ms on Linux), which is the whole latency budget of a position.
  mosquitto_int_option(mosq_, MOSQ_OPT_TCP_NODELAY, 1);
  mosquitto_connect_callback_set(mosq_, &Publisher::on_connect);
  mosquitto_disconnect_callback_set(mosq_, &Publisher::on_disconnect);
  mosquitto_publish_callback_set(mosq_, &Publisher::on_publish);
  if (!b.username.empty())
    mosquitto_username_pw_set(mosq_, b.username.c_str(), b.password.empty() ? nullptr : b.password.c_str());
  const std::string will = instance_status("offline");
  mosquitto_will_set(mosq_, instance_topic_.c_str(), static_cast<int>(will.size()), will.data(), 1, true);
  mosquitto_reconnect_delay_set(mosq_, 1, 30, true);
  // An unreachable broker now is retried by the loop thread, like a lost one.
  if (const int rc = mosquitto_connect_async(mosq_, b.host.c_str(), b.port, b.keepalive_s); rc != MOSQ_ERR_SUCCESS) {
    std::lock_guard lock(mu_);
    last_error_ = "cannot connect to MQTT broker " + b.host + ":" + std::to_string(b.port) + ": " +
                  (rc == MOSQ_ERR_ERRNO ? std::strerror(errno) : mosquitto_strerror(rc)) + " (retrying)";
  }
  if (const int rc = mosquitto_loop_start(mosq_); rc != MOSQ_ERR_SUCCESS) {
    mosquitto_destroy(mosq_);
    mosq_ = nullptr;
    throw std::runtime_error(std::string("MQTT: cannot start the client's thread: ") + mosquitto_strerror(rc));
  }
  running_ = true;
  stop_ = false;
  status_thread_ = std::thread(&Publisher::status_loop, this);
}

void Publisher::stop() {
  if (!running_) return;
  {
    std::lock_guard lock(mu_);
    stop_ = true;
  }
  wake_.notify_all();
  status_thread_.join();
  if (connected_) {
    int mid = 0;
    const std::string offline = instance_status("offline");
    mosquitto_publish(mosq_, &mid, instance_topic_.c_str(), static_cast<int>(offline.size()), offline.data(), 1, true);
    // The offline status goes out before the DISCONNECT (a clean disconnect suppresses the will).
    for (int i = 0; i < 20 && backlog_.load() > 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    mosquitto_disconnect(mosq_);
  }
  mosquitto_loop_stop(mosq_, true);
  mosquitto_destroy(mosq_);
  mosq_ = nullptr;
  connected_ = false;
  running_ = false;
}

void Publisher::publish_fix(const std::string& tag, const std::string& message) {
  if (!valid_topic_level(tag)) {
    ++dropped_topic_;
    return;
  }
  if (!connected_) {
    ++dropped_disconnected_;
    return;
  }
  if (backlog_.load() >= kMaxBacklog) {
    ++dropped_backlog_;
    return;
  }
  if (publish("uwbfuse/" + options_.site + "/tags/" + tag + "/fix", message, 0, false)) ++fixes_published_;
  else ++dropped_disconnected_;
}

void Publisher::publish_zone_event(const std::string& zone, const std::string& message) {
  if (!valid_topic_level(zone) || !connected_ || backlog_.load() >= kMaxBacklog) {
    ++zone_events_dropped_;
    return;
  }
  if (publish("uwbfuse/" + options_.site + "/zones/" + zone + "/events", message, 1, false)) ++zone_events_published_;
  else ++zone_events_dropped_;
}

void Publisher::publish_sources(bool all) {
  if (!options_.sources || !connected_) return;
  const nlohmann::json list = options_.sources();
  if (!list.is_array()) return;
  for (const auto& s : list) {
    const std::string name = s.value("name", "");
    const std::string state = s.value("state", "");
    if (!valid_topic_level(name)) {
      ++dropped_topic_;
      continue;
    }
    {
      std::lock_guard lock(mu_);
      auto it = source_states_.find(name);
      if (!all && it != source_states_.end() && it->second == state) continue;
    }
    nlohmann::json payload = s;
    payload["ts"] = os::wall_clock_ms();
    payload["instance"] = instance_id_;
    if (publish("uwbfuse/" + options_.site + "/sources/" + name + "/status", payload.dump(), 1, true)) {
      ++statuses_published_;
      std::lock_guard lock(mu_);
      source_states_[name] = state;
    }
  }
}

void Publisher::status_loop() {
  auto last_all = std::chrono::steady_clock::now() - std::chrono::hours(1);
  std::unique_lock lock(mu_);
  while (!stop_) {
    wake_.wait_for(lock, std::chrono::milliseconds(500));
    if (stop_) break;
    const auto now = std::chrono::steady_clock::now();
    const bool all = now - last_all >= std::chrono::duration<double>(options_.status_interval_s);
    lock.unlock();
    publish_sources(all);
    if (all && connected_) last_all = now;
    lock.lock();
  }
}

PublisherCounters Publisher::counters() const {
  PublisherCounters c;
  c.connected = connected_;
  c.connects = connects_;
  c.fixes_published = fixes_published_;
  c.statuses_published = statuses_published_;
  c.zone_events_published = zone_events_published_;
  c.zone_events_dropped = zone_events_dropped_;
  c.dropped_disconnected = dropped_disconnected_;
  c.dropped_backlog = dropped_backlog_;
  c.dropped_topic = dropped_topic_;
  std::lock_guard lock(mu_);
  c.last_error = last_error_;
  return c;
}

}  // namespace uwbfuse::server::mqtt
