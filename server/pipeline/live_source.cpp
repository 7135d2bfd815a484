#include "server/pipeline/live_source.h"

#include "server/log/logger.h"

#include <cmath>
#include <cstdio>
#include <variant>

#include "drivers/recording/jsonl_reader.h"
#include "drivers/transport/transport_spec.h"
#include "server/os/thread_role.h"
#include "server/pipeline/measurement_fields.h"

namespace uwbfuse::pipeline {

namespace tp = drivers::transport;

const char* to_string(SourceState s) {
  switch (s) {
    case SourceState::Connecting: return "connecting";
    case SourceState::Running: return "running";
    case SourceState::Silent: return "silent";
    case SourceState::Disconnected: return "disconnected";
    case SourceState::BackingOff: return "backing-off";
    case SourceState::Finished: return "finished";
    case SourceState::Stopped: return "stopped";
  }
  return "?";
}

namespace {

drivers::ClockAlignerConfig aligner_config(const drivers::ParserInfo& info, const SourceConfig& c) {
  drivers::ClockAlignerConfig a;
  a.wrap_period_s = info.wrap_period_s;
  a.min_latency_s = c.min_latency_s;
  return a;
}

}  // namespace

LiveSource::LiveSource(SourceConfig config, int index, MeasurementQueue& queue, const RunClock& clock,
                       tp::BackoffPolicy reconnect, std::unique_ptr<tp::Transport> transport)
    : config_(std::move(config)),
      index_(index),
      queue_(queue),
      clock_(clock),
      backoff_(reconnect),
      transport_(transport ? std::move(transport) : tp::make_transport(tp::parse_transport_spec(config_.transport))),
      parser_(make_source_parser(config_)),
      info_(source_parser_info(config_)),
      aligner_(aligner_config(info_, config_)),
      plan_(connect_plan(config_)) {
  try {
    const tp::TransportSpec spec = tp::parse_transport_spec(config_.transport);
    if (spec.kind == tp::TransportSpec::Kind::File && spec.file.pace_by_device_time)
      pacer_.emplace(spec.file.pace_speed, info_.time == drivers::TimeBase::DeviceClock ? info_.wrap_period_s : 0.0);
  } catch (const tp::TransportError&) {
    // A test's own transport behind a placeholder address: nothing to pace.
  }
  sender_clock_ = info_.time == drivers::TimeBase::RunClock && !transport_->end_is_final();
  status_.name = config_.name;
  status_.parser = config_.parser;
  status_.transport = transport_->describe();
}

LiveSource::~LiveSource() { stop(); }

void LiveSource::start() { thread_ = std::thread(&LiveSource::run, this); }

void LiveSource::stop() {
  {
    std::lock_guard lock(wake_mu_);
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

bool LiveSource::wait_s(double seconds) {
  // Sliced, so the rate meter keeps sampling (rates fall to 0 while nothing arrives).
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                            std::chrono::duration<double>(seconds));
  std::unique_lock lock(wake_mu_);
  while (!stop_) {
    const auto slice = std::min(until, std::chrono::steady_clock::now() + kReadTimeout);
    if (wake_.wait_until(lock, slice, [this] { return stop_; })) return false;
    {
      std::lock_guard s(status_mu_);
      meter_.sample(clock_.now_s(), status_.bytes, status_.messages);
    }
    if (std::chrono::steady_clock::now() >= until) return true;
  }
  return false;
}

void LiveSource::set_state(SourceState s, double retry_in_s) {
  std::string error;
  {
    std::lock_guard lock(status_mu_);
    status_.state = s;
    retry_at_s_ = std::isnan(retry_in_s) ? retry_in_s : clock_.now_s() + retry_in_s;
    error = status_.last_error;
  }
  // Connecting is too brief to mention; a repeated backoff is mentioned only with a new error.
  const bool changed = s != announced_ && s != SourceState::Connecting;
  const bool failing = s == SourceState::BackingOff || s == SourceState::Disconnected;
  const bool new_error = failing && error != announced_error_;
  if (!changed && !new_error) return;
  announced_ = s;
  announced_error_ = error;
  const bool with_error = (failing || s == SourceState::Finished || s == SourceState::Silent) && !error.empty();
  char retry[32] = "";
  if (failing) std::snprintf(retry, sizeof retry, "%.1f", retry_in_s);
  const log::Level level = failing || s == SourceState::Silent ? log::Level::warn : log::Level::info;
  if (!log::logger().enabled(level)) return;
  log::logger().log(level, "source_state",
                    {{"source", config_.name}, {"parser", config_.parser}, {"transport", status_.transport},
                     {"state", to_string(s)}, {"error", with_error ? std::string_view(error) : std::string_view()},
                     {"retry_in_s", retry}});
}

void LiveSource::note_error(const std::string& e) {
  std::lock_guard lock(status_mu_);
  status_.last_error = e;
}

void LiveSource::run() {
  server::os::set_thread_role("uwbfuse-source", server::os::ThreadRole::Normal);
  for (;;) {
    {
      std::lock_guard lock(wake_mu_);
      if (stop_) break;
    }
    set_state(SourceState::Connecting);
    try {
      transport_->open();
    } catch (const tp::TransportError& e) {
      const double delay = backoff_.next_delay();
      {
        std::lock_guard lock(status_mu_);
        ++status_.failed_attempts;
        status_.last_error = e.what();
      }
      set_state(SourceState::BackingOff, delay);
      if (!wait_s(delay)) break;
      continue;
    }
    backoff_.reset();
    aligner_.reset();  // a replugged device may have restarted its clock
    {
      std::lock_guard lock(status_mu_);
      ++status_.connects;
      ++status_.clock_resets;
    }
    set_state(SourceState::Running);
    if (!connect_once()) break;
    const tp::ReadResult end = pump();
    transport_->close();
    {
      std::lock_guard lock(wake_mu_);
      if (stop_) break;
    }
    note_error(end.error);
    if (transport_->end_is_final()) {
      // A recording's last line may lack its newline, and its last range group is still open.
      if (auto* jsonl = dynamic_cast<drivers::JsonlReader*>(parser_.get())) {
        jsonl->finish(sink_for(clock_.now_s()));
        std::lock_guard lock(status_mu_);
        status_.parser_counters = parser_->counters();
        status_.messages = status_.parser_counters.messages;
      }
      set_state(SourceState::Finished);
      return;
    }
    {
      std::lock_guard lock(status_mu_);
      ++status_.disconnects;
    }
    const double delay = backoff_.policy().initial_s;
    set_state(SourceState::Disconnected, delay);
    if (!wait_s(delay)) break;
  }
  transport_->close();
  set_state(SourceState::Stopped);
}

bool LiveSource::connect_once() {
  if (plan_.steps.empty()) return true;
  if (plan_.listen_first_ms > 0) {
    // Listen (and parse) first: a device already talking needs no start command.
    const std::uint64_t before = parser_->counters().messages;
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(plan_.listen_first_ms);
    std::uint8_t buf[kReadChunk];
    while (std::chrono::steady_clock::now() < until) {
      const tp::ReadResult r = transport_->read_some(buf, sizeof buf, kReadTimeout);
      if (r.status == tp::ReadStatus::Data) feed(buf, r.n, clock_.now_s());
      else if (r.status != tp::ReadStatus::Timeout) return true;  // pump() sees the end again
      std::lock_guard lock(wake_mu_);
      if (stop_) return false;
    }
    if (parser_->counters().messages > before) return true;
  }
  for (const ConnectStep& step : plan_.steps) {
    try {
      transport_->write(step.bytes.data(), step.bytes.size());
    } catch (const tp::TransportError& e) {
      std::lock_guard lock(status_mu_);
      ++status_.write_errors;
      status_.last_error = e.what();
      return true;  // the read loop finds out whether the connection is gone
    }
    if (step.wait_after_ms > 0 && !wait_s(step.wait_after_ms / 1000.0)) return false;
  }
  return true;
}

tp::ReadResult LiveSource::pump() {
  std::uint8_t buf[kReadChunk];
  double last_data_s = clock_.now_s();  // the connection's start counts as its first sign of life
  bool silent = false;
  bool burst = false;  // bytes came since the last pause
  const double silent_after = config_.silent_after_s;
  for (;;) {
    {
      std::lock_guard lock(wake_mu_);
      if (stop_) return {tp::ReadStatus::Timeout, 0, "stopped"};
    }
    const tp::ReadResult r = transport_->read_some(buf, sizeof buf, burst ? kPauseGap : kReadTimeout);
    const double now = clock_.now_s();
    if (const std::uint64_t dropped = transport_->dropped_messages(); dropped != transport_dropped_) {
      transport_dropped_ = dropped;
      std::lock_guard lock(status_mu_);
      status_.transport_dropped = dropped;
      status_.last_error = std::to_string(dropped) +
                           " messages dropped by the transport: over its size limit (MQTT: 1 MiB per payload; "
                           "docs/configuration.md)";
    }
    if (r.status == tp::ReadStatus::Data) {
      feed(buf, r.n, now);
      last_data_s = now;
      burst = true;
      if (silent) {
        silent = false;
        set_state(SourceState::Running);
      }
    } else {
      if (burst) paused(last_data_s);
      burst = false;
      std::lock_guard lock(status_mu_);
      meter_.sample(now, status_.bytes, status_.messages);
    }
    if (r.status == tp::ReadStatus::Closed || r.status == tp::ReadStatus::Failed) return r;
    if (r.status != tp::ReadStatus::Timeout || silent_after <= 0) continue;
    const double quiet = now - last_data_s;
    char why[160];
    if (!silent && quiet >= silent_after) {
      silent = true;
      std::snprintf(why, sizeof why, "connected but no bytes for %.1f s (is the device powered and sending?)", quiet);
      {
        std::lock_guard lock(status_mu_);
        ++status_.silences;
        status_.last_error = why;
      }
      set_state(SourceState::Silent);
    }
    if (silent && quiet >= 2 * silent_after && !transport_->end_is_final() && !transport_->silence_is_idle()) {
      std::snprintf(why, sizeof why, "no bytes for %.1f s: reconnecting (a half-open connection never recovers)", quiet);
      std::lock_guard lock(status_mu_);
      ++status_.silent_reconnects;
      return {tp::ReadStatus::Failed, 0, why};
    }
  }
}

drivers::MeasurementSink LiveSource::sink_for(double arrival_s) {
  return [this, arrival_s](const drivers::Measurement& m) mutable {
    drivers::Measurement copy = m;
    if (pacer_) {
      // Hold the message until its own timestamp says it is due; it "arrives" then.
      const double due = pacer_->due(time_of(m, std::numeric_limits<double>::quiet_NaN()), clock_.now_s());
      const double wait = due - clock_.now_s();
      if (wait > 0) wait_s(wait);
      arrival_s = clock_.now_s();
    }
    double happened = std::numeric_limits<double>::quiet_NaN();  // at its t
    std::visit(
        [&](auto& v) {
          if constexpr (requires { v.t; }) {
            if (std::isnan(v.t)) v.t = arrival_s;  // the device sent no time
            else if (info_.time == drivers::TimeBase::DeviceClock) v.t = aligner_.align(v.t, arrival_s);
            else if (info_.time == drivers::TimeBase::Arrival) v.t = arrival_s;
            else if (sender_clock_) happened = aligner_.align(v.t, arrival_s);
          }
        },
        copy);
    // After the clock alignment: the gateway's clock is learnt from every line it sends.
    if (!shard_.owns(tag_of(copy))) {
      ++other_shard_;
      return;
    }
    if (transport_->pausing_is_lossless()) {
      // A file waits for the fusion thread (its bytes stay on disk); stopping ends the wait.
      for (;;) {
        {
          std::lock_guard lock(wake_mu_);
          if (stop_) break;  // stopping: queued like any source's (the oldest IMU sample may go)
        }
        if (queue_.push_when_room(index_, copy, kReadTimeout, happened)) return;
      }
    }
    queue_.push(index_, std::move(copy), happened);
  };
}

void LiveSource::feed(const std::uint8_t* data, std::size_t n, double arrival_s) {
  // Every message this chunk completes arrived with the chunk's last byte.
  const drivers::MeasurementSink sink = sink_for(arrival_s);
  const std::uint64_t jumps_before = aligner_.clock_jumps(), relearns_before = aligner_.relearns();
  parser_->feed(data, n, sink);
  account(n, arrival_s, jumps_before, relearns_before);
}

void LiveSource::paused(double arrival_s) {
  // What the pause completes arrived with the burst's last byte.
  const drivers::MeasurementSink sink = sink_for(arrival_s);
  const std::uint64_t jumps_before = aligner_.clock_jumps(), relearns_before = aligner_.relearns();
  parser_->input_paused(sink);
  account(0, arrival_s, jumps_before, relearns_before);
}

void LiveSource::account(std::size_t n, double arrival_s, std::uint64_t jumps_before, std::uint64_t relearns_before) {
  std::lock_guard lock(status_mu_);
  status_.parser_counters = parser_->counters();
  status_.messages = status_.parser_counters.messages;
  status_.clock_resets += aligner_.clock_jumps() - jumps_before;
  status_.clock_relearns += aligner_.relearns() - relearns_before;
  status_.other_shard = other_shard_;
  if (n == 0) return;
  status_.bytes += n;
  last_byte_s_ = arrival_s;
  meter_.sample(arrival_s, status_.bytes, status_.messages);
}

SourceStatus LiveSource::status() const {
  std::lock_guard lock(status_mu_);
  SourceStatus s = status_;
  const double now = clock_.now_s();
  const auto r = meter_.rates(now, s.bytes, s.messages);
  s.bytes_per_s = r.bytes_per_s;
  s.messages_per_s = r.messages_per_s;
  if (!std::isnan(retry_at_s_)) s.retry_in_s = std::max(0.0, retry_at_s_ - now);
  if (!std::isnan(last_byte_s_)) s.last_byte_age_s = now - last_byte_s_;
  return s;
}

}  // namespace uwbfuse::pipeline
