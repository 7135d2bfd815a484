#include "server/http/websocket_hub.h"

#include <algorithm>

#include "server/http/websocket_session.h"

namespace uwbfuse::server::http {

void WebsocketHub::publish(std::string_view tag, std::string_view source, Message message) {
  published_.fetch_add(1, std::memory_order_relaxed);
  std::lock_guard lock(mutex_);
  scratch_key_.assign(tag);
  scratch_key_.push_back('\0');
  scratch_key_.append(source);
  auto it = latest_.find(scratch_key_);
  if (it == latest_.end()) {
    if (next_key_ >= key_limit_) {
      rejected_keys_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    const StreamKey key = next_key_++;
    it = latest_.emplace(scratch_key_, Latest{key, std::string(tag), std::string(source), nullptr}).first;
  }
  it->second.message = message;
  for (const auto& s : sessions_) s->offer(it->second.key, tag, source, message);
}

void WebsocketHub::publish_event(std::string_view tag, std::string_view channel, Message message) {
  published_.fetch_add(1, std::memory_order_relaxed);
  std::lock_guard lock(mutex_);
  scratch_key_.assign(tag);
  scratch_key_.push_back('\0');
  scratch_key_.append(channel);
  auto it = event_keys_.find(scratch_key_);
  if (it == event_keys_.end()) {
    if (next_key_ >= key_limit_) {
      rejected_keys_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    it = event_keys_.emplace(scratch_key_, next_key_++).first;
  }
  for (const auto& s : sessions_) s->offer(it->second, tag, kZoneEventSource, message);
}

void WebsocketHub::offer_snapshot(WebsocketSession& session) {
  for (const auto& [name, latest] : latest_) session.offer(latest.key, latest.tag, latest.source, latest.message);
}

void WebsocketHub::join(const std::shared_ptr<WebsocketSession>& session) {
  std::lock_guard lock(mutex_);
  offer_snapshot(*session);
  sessions_.push_back(session);
}

void WebsocketHub::resubscribe(WebsocketSession& session, StreamFilter filter, Message ack) {
  std::lock_guard lock(mutex_);
  session.set_filter(std::move(filter));
  session.offer_control(std::move(ack));
  offer_snapshot(session);
}

void WebsocketHub::leave(const WebsocketSession* session) {
  std::shared_ptr<WebsocketSession> last;  // destroyed after the lock is released
  std::lock_guard lock(mutex_);
  const auto it = std::find_if(sessions_.begin(), sessions_.end(), [session](const auto& s) { return s.get() == session; });
  if (it == sessions_.end()) return;
  last = std::move(*it);
  *it = std::move(sessions_.back());
  sessions_.pop_back();
}

void WebsocketHub::clear() {
  std::vector<std::shared_ptr<WebsocketSession>> released;
  std::lock_guard lock(mutex_);
  released.swap(sessions_);
}

bool WebsocketHub::any_token_streams() const {
  std::lock_guard lock(mutex_);
  return std::any_of(sessions_.begin(), sessions_.end(), [](const auto& s) { return s->token_id() != 0; });
}

std::size_t WebsocketHub::close_revoked(const std::vector<std::int64_t>& allowed) {
  std::size_t closed = 0;
  {
    std::lock_guard lock(mutex_);
    for (const auto& s : sessions_)
      if (s->token_id() != 0 && !std::binary_search(allowed.begin(), allowed.end(), s->token_id())) {
        s->close_revoked();
        ++closed;
      }
  }
  closed_revoked_.fetch_add(closed, std::memory_order_relaxed);
  return closed;
}

HubCounters WebsocketHub::counters() const {
  HubCounters c;
  {
    std::lock_guard lock(mutex_);
    c.clients = sessions_.size();
  }
  c.messages_sent = sent_.load(std::memory_order_relaxed);
  c.frames_sent = frames_.load(std::memory_order_relaxed);
  c.published = published_.load(std::memory_order_relaxed);
  c.write_wakeups = write_wakeups_.load(std::memory_order_relaxed);
  c.closed_revoked = closed_revoked_.load(std::memory_order_relaxed);
  c.dropped = dropped_.load(std::memory_order_relaxed);
  c.closed_slow = closed_slow_.load(std::memory_order_relaxed);
  c.rejected_keys = rejected_keys_.load(std::memory_order_relaxed);
  return c;
}

}  // namespace uwbfuse::server::http
