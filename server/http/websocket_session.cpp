#include "server/http/websocket_session.h"

#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>

#include <boost/asio/dispatch.hpp>
#include <boost/asio/post.hpp>
#include <boost/beast/core/bind_handler.hpp>
#include <boost/beast/core/buffers_to_string.hpp>
#include <nlohmann/json.hpp>

#include "server/http/response_headers.h"
#include "server/http/server_state.h"
#include "server/log/logger.h"

namespace uwbfuse::server::http {
namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace net = boost::asio;

namespace {
// A corked socket sends only full segments (64 KiB on loopback); flushing after this many frames
// bounds how long a frame of a client that is always a little behind can wait in the kernel.
constexpr unsigned kCorkFlushFrames = 64;
// Close reasons (static storage: they outlive the posted close).
constexpr const char* kStopping = "server stopping";
constexpr const char* kTooSlow = "send queue full: client too slow";
constexpr const char* kRevoked = "token revoked";
}  // namespace

WebsocketSession::WebsocketSession(SessionStream&& stream, std::shared_ptr<ServerState> state, StreamFilter filter,
                                   std::int64_t token_id)
    : ws_(std::move(stream)),
      state_(std::move(state)),
      token_id_(token_id),
      queue_(state_->options.ws_queue_limit),
      filter_(std::move(filter)) {}

WebsocketSession::~WebsocketSession() { state_->connections.remove(this); }

void WebsocketSession::run(beast::http::request<beast::http::string_body> request) {
  net::dispatch(ws_.get_executor(), [self = shared_from_this(), req = std::move(request)]() mutable {
    // The websocket layer has its own timeouts from here on.
    beast::get_lowest_layer(self->ws_).expires_never();
    // Nagle would hold a write behind the client's ACK of the previous one, and the client's
    // delayed ACK can take up to 40 ms.
    beast::error_code nodelay_ec;  // where it fails, frames wait for ACKs as before
    beast::get_lowest_layer(self->ws_).socket().set_option(net::ip::tcp::no_delay(true), nodelay_ec);
    auto timeouts = websocket::stream_base::timeout::suggested(beast::role_type::server);
    timeouts.handshake_timeout = self->state_->options.read_timeout;  // opening and closing
    // A client that reads nothing answers no ping either: it is dropped after this long.
    timeouts.idle_timeout = self->state_->options.ws_idle_timeout;
    timeouts.keep_alive_pings = true;
    self->ws_.set_option(timeouts);
    self->ws_.set_option(websocket::stream_base::decorator([](websocket::response_type& res) { add_security_headers(res.base()); }));
    self->ws_.read_message_max(self->state_->options.ws_read_message_limit);
    self->ws_.text(true);
    // Beast splits an outgoing message into 4 KiB frames by default, one socket write and one
    // trip through the io queue (behind every other client's work) each, so a batch frame of a
    // burst would wait several rounds over all clients. A batch is bounded by the send queue, so
    // each message goes whole.
    self->ws_.auto_fragment(false);
    self->ws_.async_accept(req, beast::bind_front_handler(&WebsocketSession::on_accept, self));
  });
}

void WebsocketSession::on_accept(beast::error_code ec) {
  if (ec) return;
  accepted_ = true;
  if (state_->stopping.load()) {
    do_close(websocket::close_code::going_away, kStopping);
    do_read();
    return;
  }
  state_->hub->join(shared_from_this());
  joined_ = true;
  do_read();
}

void WebsocketSession::do_read() {
  ws_.async_read(read_buffer_, beast::bind_front_handler(&WebsocketSession::on_read, shared_from_this()));
}

void WebsocketSession::on_read(beast::error_code ec, std::size_t) {
  if (ec) {
    // Closed, timed out or broken: nothing more will be written either.
    {
      std::lock_guard lock(mutex_);
      closing_ = true;
      queue_.clear();
    }
    if (joined_) state_->hub->leave(this);
    return;
  }
  // The only thing a client may say is a subscribe message; reading also keeps pings and close working.
  const std::string text = beast::buffers_to_string(read_buffer_.data());
  read_buffer_.consume(read_buffer_.size());
  if (joined_) on_client_message(text);
  do_read();
}

void WebsocketSession::on_client_message(std::string_view text) {
  FilterError error;
  auto filter = filter_from_message(text, error);
  if (!filter) {
    nlohmann::json j{{"type", "error"},
                     {"error", {{"code", "bad_subscription"}, {"message", error.message + " (field: " + error.parameter + ")"}}}};
    offer_control(std::make_shared<const std::string>(j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)));
    return;
  }
  auto ack = std::make_shared<const std::string>(filter->to_json());
  state_->hub->resubscribe(*this, std::move(*filter), std::move(ack));
}

void WebsocketSession::set_filter(StreamFilter filter) {
  std::lock_guard lock(mutex_);
  // The mode is fixed at the upgrade (a subscribe message has no batch field).
  filter.batch = filter_.batch;
  filter_ = std::move(filter);
}

void WebsocketSession::offer_control(Message message) { offer(kControlKey, {}, {}, message); }

void WebsocketSession::schedule_write_locked() {
  if (write_scheduled_) return;
  write_scheduled_ = true;
  state_->hub->count_write_wakeup();
  net::post(ws_.get_executor(), beast::bind_front_handler(&WebsocketSession::do_write, shared_from_this()));
}

void WebsocketSession::offer(StreamKey key, std::string_view tag, std::string_view source, const Message& message) {
  bool overflow = false;
  {
    std::lock_guard lock(mutex_);
    if (closing_) return;
    if (key != kControlKey && !filter_.matches(tag, source)) return;
    switch (queue_.push(key, message)) {
      case SendQueue::Push::queued:
        break;
      case SendQueue::Push::replaced_older:
        state_->hub->count_dropped();
        break;
      case SendQueue::Push::overflow:
        overflow = true;
        closing_ = true;
        queue_.clear();
        break;
    }
    if (!overflow) schedule_write_locked();
  }
  if (overflow) {
    state_->hub->count_closed_slow();
    log::warn("websocket_closed_slow", {{"reason", "send queue full: client too slow"}, {"code", "1008"}});
    close_with(websocket::close_code::policy_error, kTooSlow);
  }
}

void WebsocketSession::do_write() {
  bool as_array = false, more = false;
  {
    std::lock_guard lock(mutex_);
    if (closing_ || queue_.empty()) {
      write_scheduled_ = false;
    } else {
      // Protocol messages are never batched: a batch client tells them apart as objects.
      as_array = filter_.batch && queue_.front_key() != kControlKey;
      writing_ = std::move(queue_.pop()->message);
      // Only pointers move under the lock (the hub's publish waits on it); the frame is built below.
      if (as_array)
        while (!queue_.empty() && queue_.front_key() != kControlKey) batch_items_.push_back(std::move(queue_.pop()->message));
      more = !queue_.empty();
    }
  }
  if (!writing_) {
    set_cork(false);  // a write ended the backlog early (closing): let its tail go
    return;
  }
  writing_count_ = 1 + batch_items_.size();
  net::const_buffer frame = net::buffer(*writing_);
  if (as_array) {
    // The queue limit bounds the batch, so this buffer stays at most a queue's worth of messages.
    batch_frame_.assign(1, '[');
    batch_frame_ += *writing_;
    for (const auto& m : batch_items_) {
      batch_frame_ += ',';
      batch_frame_ += *m;
    }
    batch_frame_ += ']';
    batch_items_.clear();
    frame = net::buffer(batch_frame_);
  }
  if (more && (!corked_ || corked_frames_ >= kCorkFlushFrames)) {
    set_cork(false);  // flushes what the previous frames left corked
    set_cork(true);
  }
  if (corked_) ++corked_frames_;
  ws_.async_write(frame, beast::bind_front_handler(&WebsocketSession::on_write, shared_from_this()));
  // Asio tries the send inside async_write, so the frame is usually in the kernel by now: the last
  // frame of a backlog must not wait for a next one that may be half a second away.
  if (!more) set_cork(false);
}

void WebsocketSession::on_write(beast::error_code ec, std::size_t) {
  writing_.reset();
  if (ec) {
    std::lock_guard lock(mutex_);
    closing_ = true;
    write_scheduled_ = false;
    queue_.clear();
    return;
  }
  state_->hub->count_sent(writing_count_);
  do_write();
}

void WebsocketSession::set_cork(bool on) {
#ifdef TCP_CORK
  if (on == corked_) return;
  corked_ = on;
  corked_frames_ = 0;
  // Linux only; where it fails (or under another transport) frames simply leave one by one.
  const int value = on ? 1 : 0;
  ::setsockopt(beast::get_lowest_layer(ws_).socket().native_handle(), IPPROTO_TCP, TCP_CORK, &value, sizeof value);
#else
  (void)on;
#endif
}

void WebsocketSession::shutdown() { close_with(websocket::close_code::going_away, kStopping); }

void WebsocketSession::close_revoked() { close_with(websocket::close_code::policy_error, kRevoked); }

void WebsocketSession::close_with(websocket::close_code code, const char* why) {
  net::post(ws_.get_executor(), [self = shared_from_this(), code, why] { self->do_close(code, why); });
}

void WebsocketSession::do_close(websocket::close_code code, const char* why) {
  {
    std::lock_guard lock(mutex_);
    closing_ = true;
    queue_.clear();
  }
  // Before the handshake completed there is nothing to close yet; on_accept checks `stopping`.
  if (!accepted_ || close_started_) return;
  close_started_ = true;
  // Beast sends the close frame after a write in flight; the pending read then sees the reply.
  ws_.async_close(websocket::close_reason(code, why), [self = shared_from_this()](beast::error_code) {});
}

}  // namespace uwbfuse::server::http
