#pragma once
// Publishes what an instance knows on an MQTT broker, for other programs (docs/mqtt.md):
//   uwbfuse/<site>/tags/<tag>/fix             every fix, QoS 0, the WebSocket fix message
//   uwbfuse/<site>/sources/<name>/status      each source's health, retained
//   uwbfuse/<site>/instances/<id>/status      this instance online, retained; the broker says
//                                             offline for it (the last will) if it vanishes
//   uwbfuse/<site>/zones/<zone>/events        every zone enter/exit, QoS 1 (an event is not
//                                             superseded a moment later as a position is)
// libmosquitto's own thread runs the connection and reconnects (1 s doubling to 30 s). Publishing
// never blocks: while the broker is away, or more than kMaxBacklog messages wait to be written
// to it, a fix is dropped and counted (a position is stale in a second; the store keeps them
// all). Statuses are retained, so the latest one reaches the broker once it is back.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "drivers/transport/transport_spec.h"

struct mosquitto;

namespace uwbfuse::server::mqtt {

struct PublisherOptions {
  drivers::transport::MqttSettings broker;  // host, port, user, password, client_id
  std::string site = "default";
  // Each source's health object (with its "name"), read on the publisher's status thread.
  std::function<nlohmann::json()> sources;
  double status_interval_s = 5.0;  // sources republished at least this often (and on a state change)
};

struct PublisherCounters {
  bool connected = false;
  std::uint64_t connects = 0;
  std::uint64_t fixes_published = 0;
  std::uint64_t statuses_published = 0;
  std::uint64_t zone_events_published = 0;
  std::uint64_t zone_events_dropped = 0;   // while the broker was away, over the backlog, or a bad topic
  std::uint64_t dropped_disconnected = 0;  // fixes while the broker was away
  std::uint64_t dropped_backlog = 0;       // fixes over kMaxBacklog
  std::uint64_t dropped_topic = 0;         // names that cannot be a topic level (/, +, #, empty)
  std::string last_error;
};

// A tag, source or site name usable as one topic level.
bool valid_topic_level(const std::string& s);

class Publisher {
 public:
  static constexpr int kMaxBacklog = 10000;  // messages handed to the library, not yet written

  explicit Publisher(PublisherOptions options);
  ~Publisher();
  Publisher(const Publisher&) = delete;
  Publisher& operator=(const Publisher&) = delete;

  // Connects in the background: an absent broker is retried, never an error here. `instance`
  // goes into the instance's status (version, listen address, ...).
  void start(const std::string& instance_id, nlohmann::json instance);
  // Says offline (retained), disconnects, ends both threads.
  void stop();

  // Any thread; never blocks. `message`: the fix's WebSocket message.
  void publish_fix(const std::string& tag, const std::string& message);
  // Any thread; never blocks. `message`: the zone event's WebSocket message ({"type":"zone",...}).
  void publish_zone_event(const std::string& zone, const std::string& message);

  PublisherCounters counters() const;
  std::string instance_topic() const;
  const std::string& site() const { return options_.site; }

 private:
  static void on_connect(mosquitto*, void* self, int rc);
  static void on_disconnect(mosquitto*, void* self, int rc);
  static void on_publish(mosquitto*, void* self, int mid);
  bool publish(const std::string& topic, const std::string& payload, int qos, bool retain);
  void status_loop();
  void publish_sources(bool all);
  std::string instance_status(const char* state) const;

  PublisherOptions options_;
  std::string instance_id_;     // set by start(), then read-only
  nlohmann::json instance_;
  std::string instance_topic_;
  mosquitto* mosq_ = nullptr;
  std::atomic<bool> connected_{false};
  std::atomic<int> backlog_{0};
  std::atomic<std::uint64_t> connects_{0}, fixes_published_{0}, statuses_published_{0};
  std::atomic<std::uint64_t> zone_events_published_{0}, zone_events_dropped_{0};
  std::atomic<std::uint64_t> dropped_disconnected_{0}, dropped_backlog_{0}, dropped_topic_{0};
  mutable std::mutex mu_;
  std::string last_error_;
  std::map<std::string, std::string> source_states_;  // status thread only: last published state
  bool running_ = false;
  bool stop_ = false;
  std::condition_variable wake_;
  std::thread status_thread_;
};

}  // namespace uwbfuse::server::mqtt
