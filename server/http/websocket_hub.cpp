#include "server/http/websocket_hub.h"

#include <algorithm>

#include "server/http/websocket_session.h"

namespace uwbfuse::server::http {

template <class F>
void WebsocketHub::for_each_live(std::vector<std::shared_ptr<WebsocketSession>>& held, F&& f) {
  for (std::size_t i = 0; i < sessions_.size();) {
    auto s = sessions_[i].session.lock();
    if (!s) {
      sessions_[i] = std::move(sessions_.back());
      sessions_.pop_back();
      continue;
    }
    f(*s);
    held.push_back(std::move(s));
    ++i;
  }
}

void WebsocketHub::publish(std::string_view tag, std::string_view source, Message message) {
  published_.fetch_add(1, std::memory_order_relaxed);
  // Per thread and reused: no allocation per publish once it has grown to the number of clients.
  thread_local std::vector<std::shared_ptr<WebsocketSession>> held;
  {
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
    for_each_live(held, [&](WebsocketSession& s) { s.offer(it->second.key, tag, source, message); });
  }
  held.clear();
}

void WebsocketHub::publish_event(std::string_view tag, std::string_view channel, Message message) {
  published_.fetch_add(1, std::memory_order_relaxed);
  thread_local std::vector<std::shared_ptr<WebsocketSession>> held;
  {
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
    for_each_live(held, [&](WebsocketSession& s) { s.offer(it->second, tag, kZoneEventSource, message); });
  }
  held.clear();
}

void WebsocketHub::offer_snapshot(WebsocketSession& session) {
  for (const auto& [name, latest] : latest_) session.offer(latest.key, latest.tag, latest.source, latest.message);
}

void WebsocketHub::join(const std::shared_ptr<WebsocketSession>& session) {
  std::lock_guard lock(mutex_);
  // Forgetting the expired here too bounds the list when nothing is published.
  std::erase_if(sessions_, [](const Joined& j) { return j.session.expired(); });
  offer_snapshot(*session);
  sessions_.push_back(Joined{session.get(), session, session->token_id()});
}

void WebsocketHub::resubscribe(WebsocketSession& session, StreamFilter filter, Message ack) {
  std::lock_guard lock(mutex_);
  session.set_filter(std::move(filter));
  session.offer_control(std::move(ack));
  offer_snapshot(session);
}

void WebsocketHub::leave(const WebsocketSession* session) {
  std::lock_guard lock(mutex_);
  // An expired entry may carry the same address as `session` (memory reused): both go.
  std::erase_if(sessions_, [session](const Joined& j) { return j.key == session || j.session.expired(); });
}

void WebsocketHub::clear() {
  std::vector<Joined> released;
  std::lock_guard lock(mutex_);
  released.swap(sessions_);
}

bool WebsocketHub::any_token_streams() const {
  std::lock_guard lock(mutex_);
  return std::any_of(sessions_.begin(), sessions_.end(),
                     [](const Joined& j) { return j.token_id != 0 && !j.session.expired(); });
}

std::size_t WebsocketHub::close_revoked(const std::vector<std::int64_t>& allowed) {
  std::size_t closed = 0;
  std::vector<std::shared_ptr<WebsocketSession>> held;
  {
    std::lock_guard lock(mutex_);
    for_each_live(held, [&](WebsocketSession& s) {
      if (s.token_id() != 0 && !std::binary_search(allowed.begin(), allowed.end(), s.token_id())) {
        s.close_revoked();
        ++closed;
      }
    });
  }
  closed_revoked_.fetch_add(closed, std::memory_order_relaxed);
  return closed;
}

HubCounters WebsocketHub::counters() const {
  HubCounters c;
  {
    std::lock_guard lock(mutex_);
    c.clients = static_cast<std::size_t>(
        std::count_if(sessions_.begin(), sessions_.end(), [](const Joined& j) { return !j.session.expired(); }));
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
