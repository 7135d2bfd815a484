#pragma once
// The shared state of the live stream (chat-multi's shared_state): the latest message of every
// (tag, source) for the snapshot, and the WebSocket clients a published message fans out to.
// Clients are held by weak reference: the hub never keeps a session alive, so a session that ends
// without leave() is dropped the next time the hub meets it and is neither counted nor sent to.
// Every member below the counters is guarded by mutex_; the counters are atomics.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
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
  std::uint64_t write_wakeups = 0;    // client writes scheduled (posts to a client's strand)
  std::uint64_t closed_revoked = 0;   // clients closed (1008) because their token was revoked
};

class WebsocketHub {
 public:
  explicit WebsocketHub(std::size_t key_limit) : key_limit_(key_limit) {}

  // Any thread, never blocks on a client: stores `message` as the latest for (tag, source) and
  // offers it to every client's bounded queue.
  void publish(std::string_view tag, std::string_view source, Message message);
  // An event (a zone enter/exit) for every client whose filter matches (tag, kZoneEventSource).
  // Not kept for the snapshot. `channel` names its key ("dock"): a slow client's queue keeps at
  // least the newest event of each tag and channel, like the newest fix of each tag and source.
  void publish_event(std::string_view tag, std::string_view channel, Message message);

  // A session whose handshake completed: its queue gets the snapshot (the latest message of each
  // key its filter matches, ordered by tag then source) and from then on every published message
  // it matches. Holding the lock across both means no message is missed or seen twice.
  void join(const std::shared_ptr<WebsocketSession>& session);
  // A joined session changes its subscription: under the same lock, the filter is swapped, the
  // acknowledgement `ack` queued, then the snapshot of what the new filter matches.
  void resubscribe(WebsocketSession& session, StreamFilter filter, Message ack);
  // The session's read loop ended; forgets it now rather than when it is destroyed.
  void leave(const WebsocketSession* session);
  // After the io threads stopped: forget every session, so that no later publish posts to the
  // io_context about to be destroyed.
  void clear();
  // Whether any joined session runs on an API token (only then is revocation worth checking).
  bool any_token_streams() const;
  // Closes (1008 "token revoked") every joined session whose token is not in `allowed` (sorted
  // ids); returns how many.
  std::size_t close_revoked(const std::vector<std::int64_t>& allowed);

  void count_sent(std::size_t messages) {
    sent_.fetch_add(messages, std::memory_order_relaxed);
    frames_.fetch_add(1, std::memory_order_relaxed);
  }
  void count_write_wakeup() { write_wakeups_.fetch_add(1, std::memory_order_relaxed); }
  void count_dropped() { dropped_.fetch_add(1, std::memory_order_relaxed); }
  void count_closed_slow() { closed_slow_.fetch_add(1, std::memory_order_relaxed); }
  HubCounters counters() const;

 private:
  struct Latest {
    StreamKey key;
    std::string tag, source;
    Message message;
  };
  void offer_snapshot(WebsocketSession& session);
  // mutex_ held: calls f on each live session, forgetting the expired ones. The sessions visited
  // are kept alive in `held` until the caller has released the lock, so a session whose last
  // owner was the hub's temporary reference is destroyed outside it.
  template <class F>
  void for_each_live(std::vector<std::shared_ptr<WebsocketSession>>& held, F&& f);

  struct Joined {
    const WebsocketSession* key;  // for leave(), which must not take a reference
    std::weak_ptr<WebsocketSession> session;
    std::int64_t token_id;        // the session's, fixed at the upgrade
  };

  const std::size_t key_limit_;
  mutable std::mutex mutex_;
  std::map<std::string, Latest, std::less<>> latest_;  // mutex_: "tag\0source" -> latest
  std::map<std::string, StreamKey, std::less<>> event_keys_;  // mutex_: "tag\0channel" -> key
  StreamKey next_key_ = 0;                              // mutex_: keys are dense over both maps, < key_limit_
  std::string scratch_key_;                             // mutex_: reused to avoid an allocation per publish
  std::vector<Joined> sessions_;                        // mutex_: joined, not yet left
  // Atomics, any thread.
  std::atomic<std::uint64_t> sent_{0}, frames_{0}, dropped_{0}, closed_slow_{0}, rejected_keys_{0}, published_{0},
      write_wakeups_{0}, closed_revoked_{0};
};

}  // namespace uwbfuse::server::http
