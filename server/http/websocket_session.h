#pragma once
// One WebSocket client of /api/v1/stream: a strand, one outstanding write, a bounded SendQueue.
// With `?batch=1` (StreamFilter::batch, kept across resubscribes) each write carries every fix
// message queued at that moment as one JSON array frame; otherwise one frame per message, the
// socket corked while more are queued so a backlog leaves in few TCP segments.
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/http/message.hpp>
#include <boost/beast/http/string_body.hpp>
#include <boost/beast/websocket/stream.hpp>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "server/http/connection_tracker.h"
#include "server/http/send_queue.h"
#include "server/http/session_stream.h"
#include "server/http/stream_filter.h"

namespace uwbfuse::server::http {

struct ServerState;

class WebsocketSession : public Connection, public std::enable_shared_from_this<WebsocketSession> {
 public:
  // `stream`: the HTTP session's, plain or TLS (already handshaken), handed over with the upgrade.
  // `token_id`: the API token the upgrade was allowed on (0: none).
  WebsocketSession(SessionStream&& stream, std::shared_ptr<ServerState> state, StreamFilter filter,
                   std::int64_t token_id = 0);
  ~WebsocketSession() override;

  // Completes the upgrade `request` asked for, then joins the hub.
  void run(boost::beast::http::request<boost::beast::http::string_body> request);

  // Any thread (the hub, under its lock): queue `message` by the SendQueue overflow policy and
  // make sure a write is scheduled. Never blocks on the network.
  // Messages whose (tag, source) the client's filter does not match are skipped.
  void offer(StreamKey key, std::string_view tag, std::string_view source, const Message& message);
  // A message of the protocol itself (subscribed, error): not filtered.
  void offer_control(Message message);
  // The hub, under its lock (see WebsocketHub::resubscribe).
  void set_filter(StreamFilter filter);

  void shutdown() override;  // close frame 1001 going away
  // Any thread: the token this stream runs on was revoked: close frame 1008 "token revoked".
  void close_revoked();
  std::int64_t token_id() const { return token_id_; }

 private:
  void on_accept(boost::beast::error_code ec);
  void do_read();
  void on_read(boost::beast::error_code ec, std::size_t bytes);
  void on_client_message(std::string_view text);
  void schedule_write_locked();  // mutex_ held
  void do_write();
  void on_write(boost::beast::error_code ec, std::size_t bytes);
  void set_cork(bool on);  // strand-only
  void close_with(boost::beast::websocket::close_code code, const char* why);  // any thread
  void do_close(boost::beast::websocket::close_code code, const char* why);    // on the strand

  // Strand-only (the socket's strand, ws_.get_executor()).
  boost::beast::websocket::stream<SessionStream> ws_;
  boost::beast::flat_buffer read_buffer_;
  Message writing_;  // the one frame being written; keeps its bytes alive
  std::vector<Message> batch_items_;  // the messages of the batch frame being built (reused)
  std::string batch_frame_;           // the batch frame being written (reused: no allocation per frame)
  std::size_t writing_count_ = 0;     // messages in the frame being written
  bool corked_ = false;               // TCP_CORK set on the socket
  unsigned corked_frames_ = 0;        // frames written since the cork was set
  bool accepted_ = false;
  bool close_started_ = false;
  bool joined_ = false;

  // Set at construction, read from any thread.
  const std::shared_ptr<ServerState> state_;
  const std::int64_t token_id_;

  // Guarded by mutex_: shared with offer() callers (the hub, under its own lock, taken first).
  std::mutex mutex_;
  SendQueue queue_;
  StreamFilter filter_;
  bool write_scheduled_ = false;  // a do_write is posted or a write is in flight
  bool closing_ = false;          // no more frames: queue cleared, close requested
};

}  // namespace uwbfuse::server::http
