#include "server/http/stream_token_recheck.h"

#include <boost/asio/post.hpp>

#include "server/http/server_state.h"
#include "server/log/logger.h"

namespace uwbfuse::server::http {
namespace net = boost::asio;

StreamTokenRecheck::StreamTokenRecheck(net::io_context& ioc, std::shared_ptr<ServerState> state)
    : strand_(net::make_strand(ioc)), timer_(strand_), state_(std::move(state)) {}

void StreamTokenRecheck::run() {
  net::post(strand_, [self = shared_from_this()] { self->arm(); });
}

void StreamTokenRecheck::stop() {
  net::post(strand_, [self = shared_from_this()] {
    self->stopped_ = true;
    self->timer_.cancel();
  });
}

void StreamTokenRecheck::arm() {
  if (stopped_) return;
  timer_.expires_after(state_->options.stream_token_recheck);
  timer_.async_wait([self = shared_from_this()](boost::system::error_code ec) {
    if (ec || self->stopped_) return;
    self->check();
    self->arm();
  });
}

void StreamTokenRecheck::check() {
  if (!state_->stream_tokens || !state_->hub->any_token_streams() || in_flight_.exchange(true)) return;
  auto work = [self = shared_from_this()] {
    try {
      const std::size_t closed = self->state_->hub->close_revoked(self->state_->stream_tokens());
      if (closed > 0)
        log::info("stream_token_revoked", {{"streams_closed", std::to_string(closed)}, {"code", "1008"}});
    } catch (const std::exception& e) {
      // The database is unreadable for a moment: the streams stay until a check succeeds.
      log::warn("stream_token_check_failed", {{"error", e.what()}});
    }
    self->in_flight_.store(false);
  };
  // A full worker queue means busy REST traffic: skip this round rather than queue behind it.
  if (!state_->workers.try_submit(std::move(work))) in_flight_.store(false);
}

}  // namespace uwbfuse::server::http
