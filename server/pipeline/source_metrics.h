#pragma once
// The sources' counters and gauges (/metrics uwbfuse_source_*, the numbers of each /health
// "sources" entry), shared by the live sources and the simulator's: label `source` is the
// source's name, the entry's "name".
#include "server/obs/metric.h"

namespace uwbfuse::pipeline::source_metrics {

using obs::counter;
using obs::gauge;
using obs::Json;

inline constexpr obs::Metric kBytes = counter("uwbfuse_source_bytes_total", "Bytes read from the source.", "sources[name=source]/bytes");
inline constexpr obs::Metric kMessages = counter("uwbfuse_source_messages_total", "Measurements the source's parser produced.", "sources[name=source]/messages");
inline constexpr obs::Metric kBadFrames = counter("uwbfuse_source_bad_frames_total", "Frames or lines the parser refused (bad checksum, malformed).", "sources[name=source]/bad_frames");
inline constexpr obs::Metric kIgnored = counter("uwbfuse_source_ignored_total", "Well-formed messages the parser does not use.", "sources[name=source]/ignored");
inline constexpr obs::Metric kResyncs = counter("uwbfuse_source_resyncs_total", "Times the parser skipped bytes to find the next frame.", "sources[name=source]/resyncs");
inline constexpr obs::Metric kQueueDrops = counter("uwbfuse_source_queue_drops_total", "The source's measurements dropped by the full measurement queue.", "sources[name=source]/queue_drops");
inline constexpr obs::Metric kConnects = counter("uwbfuse_source_connects_total", "Successful opens of the source's transport.", "sources[name=source]/connects");
inline constexpr obs::Metric kDisconnects = counter("uwbfuse_source_disconnects_total", "Connections lost (peer closed, unplugged, I/O error).", "sources[name=source]/disconnects");
inline constexpr obs::Metric kFailedAttempts = counter("uwbfuse_source_failed_attempts_total", "Opens that failed.", "sources[name=source]/failed_attempts");
inline constexpr obs::Metric kWriteErrors = counter("uwbfuse_source_write_errors_total", "Connect commands that could not be sent to the device.", "sources[name=source]/write_errors");
inline constexpr obs::Metric kClockResets = counter("uwbfuse_source_clock_resets_total", "Clock alignment restarted (reconnect or device clock jump).", "sources[name=source]/clock_resets");
inline constexpr obs::Metric kClockRelearns = counter("uwbfuse_source_clock_relearns_total", "Clock offset re-anchored (a lasting step under the jump threshold).", "sources[name=source]/clock_relearns");
inline constexpr obs::Metric kSilences = counter("uwbfuse_source_silences_total", "Times the connection went silent for silent_after_s.", "sources[name=source]/silences");
inline constexpr obs::Metric kSilentReconnects = counter("uwbfuse_source_silent_reconnects_total", "Silent TCP or serial connections dropped and reopened.", "sources[name=source]/silent_reconnects");
inline constexpr obs::Metric kTransportDropped = counter("uwbfuse_source_transport_dropped_total", "Messages the transport dropped (MQTT payloads over its limit).", "sources[name=source]/transport_dropped");
inline constexpr obs::Metric kSkippedOtherShard = counter("uwbfuse_source_other_shard_total", "Measurements of tags another shard fuses, skipped before the queue.", "sources[name=source]/other_shard");
inline constexpr obs::Metric kBytesRate = gauge("uwbfuse_source_bytes_per_second", "Bytes per second read lately.", "", "sources[name=source]/bytes_per_s", Json::number);
inline constexpr obs::Metric kMessagesRate = gauge("uwbfuse_source_messages_per_second", "Measurements per second lately.", "", "sources[name=source]/messages_per_s", Json::number);
inline constexpr obs::Metric kLastByteAge = gauge("uwbfuse_source_last_byte_age_seconds", "Seconds since the source's last byte (absent before the first).", "seconds", "sources[name=source]/last_byte_age_s", Json::number);
inline constexpr obs::Metric kRetryIn = gauge("uwbfuse_source_retry_in_seconds", "Seconds to the next connection attempt while disconnected or backing off (absent otherwise).", "seconds", "sources[name=source]/retry_in_s", Json::number);
inline constexpr obs::Metric kLastT = gauge("uwbfuse_source_last_t_seconds", "Run-clock time of the simulated source's newest measurement, s.", "seconds", "sources[name=source]/last_t_s", Json::number);
inline constexpr obs::Metric kState = gauge("uwbfuse_source_state", "1 for the source's current state, 0 for the others.");

}  // namespace uwbfuse::pipeline::source_metrics

#include <cstdint>
#include <string>

#include "drivers/measurement.h"

namespace uwbfuse::pipeline {

// The counts every source has: bytes and measurements (`bytes`, `messages`: the live sources count
// what the transport delivered) and the parser's refusals.
void collect_source_counts(const std::string& name, std::uint64_t bytes, std::uint64_t messages,
                           const drivers::ParserCounters& parser, obs::Samples& s);

}  // namespace uwbfuse::pipeline
