#pragma once
// The shared state of the live stream (chat-multi's shared_state): the latest message of every
// (tag, source) for the snapshot, and the WebSocket clients a published message fans out to.
//
// Fan-out per burst: publish() (the pipeline thread, once per fix) only records the message in a
// bounded pending queue and, if no fan-out is scheduled yet, posts one fan_out() to the hub's
// strand. fan_out() takes everything pending and offers it to each client in one call, so a burst
// of fixes costs each client one lock and at most one write wakeup instead of one per fix, and the
// pipeline thread never touches a client's queue (docs/architecture.md, "Live stream").
#include <atomic>
#include <boost/asio/any_io_executor.hpp>
#include <boost/asio/strand.hpp>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "server/http/send_queue.h"
#include "server/http/stream_filter.h"

namespace uwbfuse::server::http {

class WebsocketSession;

struct HubCounters {
  std::size_t clients = 0;            // WebSocket clients connected now
  std::uint64_t messages_sent = 0;    // messages written to clients, snapshot included (a batch frame counts each)
  std::uint64_t frames_sent = 0;      // WebSocket frames written (a batch frame counts once)
  std::uint64_t dropped = 0;          // queued messages replaced by a newer one of the same key
  std::uint64_t closed_slow = 0;      // clients closed (1008) because their queue had no room
  std::uint64_t rejected_keys = 0;    // messages refused because stream_key_limit keys exist
  std::uint64_t published = 0;        // messages published (fixes)
  std::uint64_t fan_outs = 0;         // fan_out() runs: one per burst of published messages
  std::uint64_t write_wakeups = 0;    // client writes scheduled (a post to the client's strand)
};

// One message of a fan-out batch as a client sees it; tag and source point into the hub's key
// table, which never removes a key.
struct FanoutItem {
  StreamKey key;
  std::string_view tag, source;
  Message message;
};

class WebsocketHub {
 public:
  // `queue_limit`: the clients' queue limit; the pending queue holds at least that many messages
  // (and at least one per key, so it can always keep the newest of every key).
  WebsocketHub(std::size_t key_limit, std::size_t queue_limit);

  // The io threads' executor, before the first client: fan-outs run on a strand of it. Until then
  // (and after detach()) publish() fans out inline.
  void attach(const boost::asio::any_io_executor& executor);
  void detach();

  // Any thread, never blocks on a client: queues `message` for the next fan-out. When more is
  // pending than the limit, the oldest message of a key with a newer one pending is dropped (the
  // SendQueue policy; counted in `dropped` once, for every client).
  void publish(std::string_view tag, std::string_view source, Message message);

  // Fans out what is pending now, on the calling thread: stop() does, so what was published before
  // it reaches the clients ahead of their close frames.
  void flush() { fan_out(); }

  // A session whose handshake completed: its queue gets the snapshot (the latest fanned-out
  // message of each key its filter matches, ordered by tag then source) and from then on every
  // fan-out. The snapshot holds what earlier fan-outs delivered and a pending message is in the
  // next fan-out, so no message is missed or seen twice.
  void join(const std::shared_ptr<WebsocketSession>& session);
  // A joined session changes its subscription: between fan-outs, the filter is swapped, the
  // acknowledgement `ack` queued, then the snapshot of what the new filter matches.
  void resubscribe(WebsocketSession& session, StreamFilter filter, Message ack);
  // The session's read loop ended; drops the hub's reference to it.
  void leave(const WebsocketSession* session);
  // After the io threads stopped: release every session still held.
  void clear();

  void count_sent(std::size_t messages) {
    sent_.fetch_add(messages, std::memory_order_relaxed);
    frames_.fetch_add(1, std::memory_order_relaxed);
  }
  void count_dropped(std::size_t n = 1) { dropped_.fetch_add(n, std::memory_order_relaxed); }
  void count_closed_slow() { closed_slow_.fetch_add(1, std::memory_order_relaxed); }
  void count_write_wakeup() { write_wakeups_.fetch_add(1, std::memory_order_relaxed); }
  HubCounters counters() const;

 private:
  struct Latest {
    std::string tag, source;
    Message message;  // the latest fanned out; null until the first fan-out of the key
  };
  void fan_out();
  void offer_snapshot(WebsocketSession& session);

  std::size_t key_limit_;
  // Lock order: fanout_mutex_, then mutex_, then a session's. publish() takes mutex_ only, so the
  // pipeline never waits for a fan-out to finish its offers.
  std::mutex fanout_mutex_;  // one fan-out, join or resubscribe at a time; sessions_ changes under both
  mutable std::mutex mutex_;
  std::map<std::string, StreamKey, std::less<>> keys_;  // "tag\0source" -> key
  std::deque<Latest> latest_;  // by key; appended under mutex_, so elements (and their strings) never move
  std::string scratch_key_;                             // reused to avoid an allocation per publish
  SendQueue pending_;                                   // published, not yet fanned out
  bool fan_out_posted_ = false;
  std::optional<boost::asio::strand<boost::asio::any_io_executor>> strand_;
  std::vector<std::shared_ptr<WebsocketSession>> sessions_;
  std::vector<FanoutItem> batch_;  // fan_out's, under fanout_mutex_ (reused)
  std::atomic<std::uint64_t> sent_{0}, frames_{0}, dropped_{0}, closed_slow_{0}, rejected_keys_{0}, published_{0},
      fan_outs_{0}, write_wakeups_{0};
};

}  // namespace uwbfuse::server::http
