#include "server/http/websocket_hub.h"

#include <algorithm>
#include <boost/asio/post.hpp>

#include "server/http/websocket_session.h"

namespace uwbfuse::server::http {

// At least one pending message per key, so a full pending queue always has an older message of
// some key to drop and never overflows (SendQueue's policy).
WebsocketHub::WebsocketHub(std::size_t key_limit, std::size_t queue_limit)
    : key_limit_(key_limit), pending_(std::max({key_limit, queue_limit, std::size_t{1}})) {}

void WebsocketHub::attach(const boost::asio::any_io_executor& executor) {
  std::lock_guard lock(mutex_);
  strand_.emplace(executor);
}

void WebsocketHub::detach() {
  std::lock_guard lock(mutex_);
  strand_.reset();
  // A fan-out posted to the stopped io_context never runs; the next publish fans out inline.
  fan_out_posted_ = false;
}

void WebsocketHub::publish(std::string_view tag, std::string_view source, Message message) {
  published_.fetch_add(1, std::memory_order_relaxed);
  bool inline_fan_out = false;
  {
    std::lock_guard lock(mutex_);
    scratch_key_.assign(tag);
    scratch_key_.push_back('\0');
    scratch_key_.append(source);
    auto it = keys_.find(scratch_key_);
    if (it == keys_.end()) {
      if (keys_.size() >= key_limit_) {
        rejected_keys_.fetch_add(1, std::memory_order_relaxed);
        return;
      }
      const auto key = static_cast<StreamKey>(latest_.size());
      latest_.push_back(Latest{std::string(tag), std::string(source), nullptr});
      it = keys_.emplace(scratch_key_, key).first;
    }
    if (pending_.push(it->second, std::move(message)) != SendQueue::Push::queued) count_dropped();
    if (!fan_out_posted_) {
      fan_out_posted_ = true;
      // Posted under the lock so detach() cannot reset the strand in between; a post is a queue
      // push and, when the io thread sleeps, one wakeup -- the only one this burst costs.
      if (strand_) boost::asio::post(*strand_, [this] { fan_out(); });
      else inline_fan_out = true;
    }
  }
  if (inline_fan_out) fan_out();
}

void WebsocketHub::fan_out() {
  std::lock_guard fan(fanout_mutex_);
  {
    std::lock_guard lock(mutex_);
    fan_out_posted_ = false;  // from here on a publish needs a new fan-out
    while (auto item = pending_.pop()) {
      Latest& latest = latest_[item->key];
      latest.message = item->message;  // the snapshot holds what has been fanned out
      batch_.push_back(FanoutItem{item->key, latest.tag, latest.source, std::move(item->message)});
    }
  }
  fan_outs_.fetch_add(1, std::memory_order_relaxed);
  if (!batch_.empty())
    for (const auto& s : sessions_) s->offer_batch(batch_);
  batch_.clear();
}

void WebsocketHub::offer_snapshot(WebsocketSession& session) {
  std::vector<FanoutItem> snapshot;
  {
    std::lock_guard lock(mutex_);
    snapshot.reserve(keys_.size());
    for (const auto& [name, key] : keys_) {
      const Latest& latest = latest_[key];
      if (latest.message) snapshot.push_back(FanoutItem{key, latest.tag, latest.source, latest.message});
    }
  }
  session.offer_batch(snapshot);
}

void WebsocketHub::join(const std::shared_ptr<WebsocketSession>& session) {
  std::lock_guard fan(fanout_mutex_);
  offer_snapshot(*session);
  std::lock_guard lock(mutex_);
  sessions_.push_back(session);
}

void WebsocketHub::resubscribe(WebsocketSession& session, StreamFilter filter, Message ack) {
  std::lock_guard fan(fanout_mutex_);
  session.set_filter(std::move(filter));
  session.offer_control(std::move(ack));
  offer_snapshot(session);
}

void WebsocketHub::leave(const WebsocketSession* session) {
  std::shared_ptr<WebsocketSession> last;  // destroyed after the locks are released
  std::lock_guard fan(fanout_mutex_);
  std::lock_guard lock(mutex_);
  const auto it = std::find_if(sessions_.begin(), sessions_.end(), [session](const auto& s) { return s.get() == session; });
  if (it == sessions_.end()) return;
  last = std::move(*it);
  *it = std::move(sessions_.back());
  sessions_.pop_back();
}

void WebsocketHub::clear() {
  std::vector<std::shared_ptr<WebsocketSession>> released;
  std::lock_guard fan(fanout_mutex_);
  std::lock_guard lock(mutex_);
  released.swap(sessions_);
}

HubCounters WebsocketHub::counters() const {
  HubCounters c;
  {
    std::lock_guard lock(mutex_);
    c.clients = sessions_.size();
  }
  c.messages_sent = sent_.load(std::memory_order_relaxed);
  c.frames_sent = frames_.load(std::memory_order_relaxed);
  c.dropped = dropped_.load(std::memory_order_relaxed);
  c.closed_slow = closed_slow_.load(std::memory_order_relaxed);
  c.rejected_keys = rejected_keys_.load(std::memory_order_relaxed);
  c.published = published_.load(std::memory_order_relaxed);
  c.fan_outs = fan_outs_.load(std::memory_order_relaxed);
  c.write_wakeups = write_wakeups_.load(std::memory_order_relaxed);
  return c;
}

}  // namespace uwbfuse::server::http
