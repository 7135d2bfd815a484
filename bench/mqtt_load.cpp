// uwbfuse-mqtt-load: the capacity benchmark's gateway and consumer (driven by
// bench/mqtt_capacity.py, docs/benchmarks.md). It publishes N tags' measurements on a broker the
// way UWB gateways do, each tag's recording lines (a simulated recording, the tag id rewritten):
// every 100 ms one message with the epoch's range lines (10 Hz ranging) and one with the ten IMU
// lines of that 100 ms (100 Hz IMU, batched 10 per message), sent at the end of the 100 ms as a
// gateway sends what it has measured, the tags spread evenly over each 100 ms. It subscribes to
// uwbfuse/<site>/tags/+/fix and measures, from the publication of the range message of the same
// tag and t: the fused position's latency (its first fix, provisional or time-ordered), the
// time-ordered fused fix's and the UWB-only fix's. Prints one JSON object.
//
// Latencies count the epochs sent after the first --warmup seconds (a tag's first fused fix
// waits for its filter to converge); all_latency_ms counts every epoch.
//
//   uwbfuse-mqtt-load --port P --tags N --seconds S --recording paper.jsonl [--site s1] [--qos 1]
//                     [--warmup 3]
#include <mosquitto.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/os/wall_clock.h"

namespace {

using Clock = std::chrono::steady_clock;

struct Slot {               // one 100 ms of one tag's recording
  std::string ranges;       // the epoch's range lines (may be empty)
  std::string imu;          // the IMU lines of the 100 ms
  long long range_t_ms = -1;  // the epoch's t, ms (the fixes' t)
};

struct Options {
  int port = 1883;
  int tags = 10;
  double seconds = 60;
  std::string recording;
  std::string site = "s1";
  int qos = 1;
  double warmup = 3.0;  // s
};

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--port") o.port = std::stoi(v);
    else if (k == "--tags") o.tags = std::stoi(v);
    else if (k == "--seconds") o.seconds = std::stod(v);
    else if (k == "--recording") o.recording = v;
    else if (k == "--site") o.site = v;
    else if (k == "--qos") o.qos = std::stoi(v);
    else if (k == "--warmup") o.warmup = std::stod(v);
    else throw std::runtime_error("unknown option " + k);
  }
  if (o.recording.empty()) throw std::runtime_error("--recording FILE (uwbfuse simulate --scenario paper --out FILE)");
  return o;
}

// The recording's tag-T0 lines in 100 ms slots; "T0" is replaced per tag when publishing.
std::vector<Slot> slots_of(const std::string& path, double seconds) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::vector<Slot> slots(static_cast<std::size_t>(std::ceil(seconds * 10.0)) + 1);
  std::string line;
  while (std::getline(in, line)) {
    const auto j = nlohmann::json::parse(line, nullptr, false);
    if (!j.is_object() || !j.contains("t")) continue;
    const std::string type = j.value("type", "");
    const double t = j["t"].get<double>();
    const auto k = static_cast<std::size_t>(std::floor(t * 10.0));
    if (k >= slots.size()) continue;
    if (type == "range") {
      slots[k].ranges += line + "\n";
      slots[k].range_t_ms = std::llround(t * 1000.0);
    } else if (type == "imu") {
      slots[k].imu += line + "\n";
    }
  }
  return slots;
}

std::string with_tag(const std::string& lines, const std::string& tag) {
  std::string out;
  out.reserve(lines.size() + 64);
  const std::string from = "\"tag\":\"T0\"", to = "\"tag\":\"" + tag + "\"";
  std::size_t pos = 0;
  for (;;) {
    const auto at = lines.find(from, pos);
    if (at == std::string::npos) break;
    out.append(lines, pos, at - pos);
    out += to;
    pos = at + from.size();
  }
  out.append(lines, pos, std::string::npos);
  return out;
}

struct Sent {
  Clock::time_point at;     // the range message's publication
  std::int64_t wall_ms = 0; // the same, Unix epoch ms (what a fix's `ts`, when it was made, is on)
  bool counted = true;      // sent after the warm-up
  bool positioned = false;  // a fused fix (provisional or not) has arrived for it
};

struct Latency {
  std::mutex mu;
  std::unordered_map<std::string, Sent> sent;  // "tag/t_ms" -> publication
  std::vector<double> ms;        // per range epoch: its first fused fix (provisional or time-ordered)
  std::vector<double> final_ms;  // per time-ordered fused fix
  std::vector<double> uwb_ms;    // per UWB-only fix
  std::vector<double> made_ms;   // per range epoch: publication -> its first fused fix made (`ts`)
  std::vector<double> delivery_ms;  // per range epoch: its first fused fix made -> received
  std::vector<double> all_ms;    // as ms, warm-up included
  std::map<std::string, std::uint64_t> fixes_per_tag;
  std::uint64_t fixes = 0, provisional = 0, unmatched = 0;  // fixes: the time-ordered ones (what is stored)
};

void on_message(mosquitto*, void* self, const mosquitto_message* m) {
  auto& lat = *static_cast<Latency*>(self);
  const auto now = Clock::now();
  const auto j = nlohmann::json::parse(static_cast<const char*>(m->payload),
                                       static_cast<const char*>(m->payload) + m->payloadlen, nullptr, false);
  if (!j.is_object()) return;
  const std::string tag = j.value("tag", "");
  const long long t_ms = std::llround(j.value("t", 0.0) * 1000.0);
  const bool provisional = j.value("provisional", false);
  const bool fused = j.value("source", "") == "fused";
  std::lock_guard lk(lat.mu);
  if (provisional) {
    ++lat.provisional;
  } else {
    ++lat.fixes;
    ++lat.fixes_per_tag[tag];
  }
  const auto it = lat.sent.find(tag + "/" + std::to_string(t_ms));
  if (it == lat.sent.end()) {
    ++lat.unmatched;
    return;
  }
  const double ms = std::chrono::duration<double, std::milli>(now - it->second.at).count();
  if (fused && !it->second.positioned) lat.all_ms.push_back(ms);
  if (!it->second.counted) {
    it->second.positioned = it->second.positioned || fused;
    return;
  }
  if (!fused) {
    lat.uwb_ms.push_back(ms);
    return;
  }
  if (!provisional) lat.final_ms.push_back(ms);
  if (!it->second.positioned) {
    it->second.positioned = true;
    lat.ms.push_back(ms);
    const std::int64_t ts = j.value("ts", std::int64_t{0});
    lat.made_ms.push_back(static_cast<double>(ts - it->second.wall_ms));
    lat.delivery_ms.push_back(static_cast<double>(uwbfuse::server::os::wall_clock_ms() - ts));
  }
}


double percentile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

nlohmann::json percentiles(const std::vector<double>& v) {
  return {{"p50", percentile(v, 0.50)}, {"p99", percentile(v, 0.99)}, {"max", percentile(v, 1.0)}};
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Options o = parse(argc, argv);
    const auto slots = slots_of(o.recording, o.seconds);
    mosquitto_lib_init();
    Latency lat;
    mosquitto* pub = mosquitto_new("uwbfuse-load-pub", true, nullptr);
    mosquitto* sub = mosquitto_new("uwbfuse-load-sub", true, &lat);
    if (!pub || !sub) throw std::runtime_error("mosquitto_new failed");
    // Gateways and consumers that care about latency disable Nagle's algorithm.
    mosquitto_int_option(pub, MOSQ_OPT_TCP_NODELAY, 1);
    mosquitto_int_option(sub, MOSQ_OPT_TCP_NODELAY, 1);
    mosquitto_max_inflight_messages_set(pub, 0);  // no in-flight window: QoS 1 must not throttle the gateway
    mosquitto_message_callback_set(sub, on_message);
    if (mosquitto_connect(pub, "127.0.0.1", o.port, 30) != MOSQ_ERR_SUCCESS ||
        mosquitto_connect(sub, "127.0.0.1", o.port, 30) != MOSQ_ERR_SUCCESS)
      throw std::runtime_error("cannot connect to the broker on port " + std::to_string(o.port));
    const std::string fix_topic = "uwbfuse/" + o.site + "/tags/+/fix";
    mosquitto_subscribe(sub, nullptr, fix_topic.c_str(), 0);
    mosquitto_loop_start(pub);
    mosquitto_loop_start(sub);
    std::this_thread::sleep_for(std::chrono::milliseconds(300));

    std::vector<std::string> tags(static_cast<std::size_t>(o.tags));
    for (int i = 0; i < o.tags; ++i) tags[static_cast<std::size_t>(i)] = std::string("L").append(std::to_string(i));
    // measurements: what the server stores as rows, an IMU line each and a range epoch each.
    std::uint64_t messages = 0, lines = 0, bytes = 0, publish_errors = 0, measurements = 0;
    std::uint64_t behind_ticks = 0;
    const auto start = Clock::now();
    const int ticks = static_cast<int>(std::floor(o.seconds * 100.0));  // 10 ms ticks
    for (int tick = 0; tick < ticks; ++tick) {
      const auto due = start + std::chrono::milliseconds(10 * tick);
      if (Clock::now() > due + std::chrono::milliseconds(10)) ++behind_ticks;
      std::this_thread::sleep_until(due);
      // A gateway sends what it has measured: the 100 ms of slot k go out at its end.
      if (tick < 10) continue;
      const std::size_t slot = static_cast<std::size_t>(tick / 10 - 1);
      if (slot >= slots.size()) break;
      for (int i = tick % 10; i < o.tags; i += 10) {  // a tenth of the tags each 10 ms
        const std::string& tag = tags[static_cast<std::size_t>(i)];
        const std::string topic = "site/gw" + std::to_string(i % 4) + "/lines";
        // The epoch's ranges first, then the IMU batch (the reorder window puts them in time
        // order whichever comes first; docs/mqtt.md, "The gateway's clock").
        for (const std::string* part : {&slots[slot].ranges, &slots[slot].imu}) {
          if (part->empty()) continue;
          const std::string payload = with_tag(*part, tag);
          if (part == &slots[slot].ranges) {
            std::lock_guard lk(lat.mu);
            Sent& sent = lat.sent[tag + "/" + std::to_string(slots[slot].range_t_ms)];
            sent.at = Clock::now();
            sent.wall_ms = uwbfuse::server::os::wall_clock_ms();
            sent.counted = std::chrono::duration<double>(sent.at - start).count() >= o.warmup;
          }
          if (mosquitto_publish(pub, nullptr, topic.c_str(), static_cast<int>(payload.size()), payload.data(), o.qos,
                                false) != MOSQ_ERR_SUCCESS)
            ++publish_errors;
          ++messages;
          bytes += payload.size();
          const auto n = static_cast<std::uint64_t>(std::count(payload.begin(), payload.end(), '\n'));
          lines += n;
          measurements += part == &slots[slot].ranges ? 1 : n;
        }
      }
    }
    const double sent_s = std::chrono::duration<double>(Clock::now() - start).count();
    // The last fixes: give the pipeline 3 s to drain.
    std::this_thread::sleep_for(std::chrono::seconds(3));
    mosquitto_disconnect(pub);
    mosquitto_disconnect(sub);
    mosquitto_loop_stop(pub, false);
    mosquitto_loop_stop(sub, false);
    std::lock_guard lk(lat.mu);
    std::uint64_t min_per_tag = ~0ULL;
    for (const auto& t : tags) min_per_tag = std::min<std::uint64_t>(min_per_tag, lat.fixes_per_tag[t]);
    const nlohmann::json out = {
        {"tags", o.tags},
        {"seconds", sent_s},
        {"messages", messages},
        {"messages_per_s", static_cast<double>(messages) / sent_s},
        {"lines", lines},
        {"measurements", measurements},
        {"bytes", bytes},
        {"publish_errors", publish_errors},
        {"behind_ticks", behind_ticks},
        {"fixes_received", lat.fixes},
        {"provisional_received", lat.provisional},
        {"epochs_positioned", lat.ms.size()},
        {"fixes_unmatched", lat.unmatched},
        {"min_fixes_per_tag", o.tags ? min_per_tag : 0},
        {"latency_ms", percentiles(lat.ms)},
        {"final_latency_ms", percentiles(lat.final_ms)},
        {"uwb_latency_ms", percentiles(lat.uwb_ms)},
        {"made_latency_ms", percentiles(lat.made_ms)},
        {"delivery_latency_ms", percentiles(lat.delivery_ms)},
        {"all_latency_ms", percentiles(lat.all_ms)},
        {"warmup_s", o.warmup}};
    std::printf("%s\n", out.dump().c_str());
    mosquitto_destroy(pub);
    mosquitto_destroy(sub);
    mosquitto_lib_cleanup();
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "uwbfuse-mqtt-load: %s\n", e.what());
    return 2;
  }
}
