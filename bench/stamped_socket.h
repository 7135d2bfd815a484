#pragma once
// A TCP socket for a Beast WebSocket client whose reads go through recvmsg with SO_TIMESTAMPNS,
// so the client knows when the kernel received the bytes of its last read (CLOCK_REALTIME, the
// clock of the server's `ts`). uwbfuse-load uses it to time a fix's arrival independently of when
// its own client thread got a core to read it: on a machine where the clients share the cores with
// the server, the read time also counts the tool's own scheduling.
//
// For TCP the kernel reports the timestamp of the newest segment a read took data from, so the
// stamp of the read that completed a frame is an upper bound of when that frame had arrived.
#include <sys/socket.h>
#include <time.h>

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core/error.hpp>
#include <boost/beast/core/role.hpp>
#include <boost/beast/websocket/teardown.hpp>
#include <cerrno>
#include <cstring>
#include <utility>

namespace uwbfuse::bench {

class StampedSocket {
 public:
  using socket_type = boost::asio::ip::tcp::socket;
  using executor_type = socket_type::executor_type;

  explicit StampedSocket(boost::asio::io_context& ioc) : socket_(ioc) {}

  socket_type& socket() { return socket_; }
  executor_type get_executor() { return socket_.get_executor(); }
  // Turns the timestamps on; after connect.
  void enable_timestamps() {
    const int on = 1;
    if (::setsockopt(socket_.native_handle(), SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) != 0)
      throw boost::system::system_error(errno, boost::system::system_category(), "SO_TIMESTAMPNS");
  }
  // Microseconds since the Unix epoch at which the kernel received the data of the last read; 0
  // before the first read with a timestamp.
  long long last_arrival_us() const { return last_arrival_us_; }

  // Synchronous, for the handshake (which comes before the timestamps matter).
  template <class MutableBuffers>
  std::size_t read_some(const MutableBuffers& b) { return socket_.read_some(b); }
  template <class MutableBuffers>
  std::size_t read_some(const MutableBuffers& b, boost::beast::error_code& ec) { return socket_.read_some(b, ec); }
  template <class ConstBuffers>
  std::size_t write_some(const ConstBuffers& b) { return socket_.write_some(b); }
  template <class ConstBuffers>
  std::size_t write_some(const ConstBuffers& b, boost::beast::error_code& ec) { return socket_.write_some(b, ec); }

  template <class ConstBuffers, class Handler>
  void async_write_some(const ConstBuffers& b, Handler&& handler) {
    socket_.async_write_some(b, std::forward<Handler>(handler));
  }
  // Waits until readable, then one non-blocking recvmsg into `buffers` (Beast passes one buffer).
  template <class MutableBuffers, class Handler>
  void async_read_some(const MutableBuffers& buffers, Handler&& handler) {
    socket_.async_wait(socket_type::wait_read, [this, buffers, h = std::forward<Handler>(handler)](
                                                   boost::beast::error_code ec) mutable {
      if (ec) return h(ec, std::size_t{0});
      iovec iov[8];
      std::size_t n_iov = 0;
      for (auto it = boost::asio::buffer_sequence_begin(buffers);
           it != boost::asio::buffer_sequence_end(buffers) && n_iov < 8; ++it) {
        const boost::asio::mutable_buffer b = *it;
        iov[n_iov++] = {b.data(), b.size()};
      }
      alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec))];
      msghdr msg{};
      msg.msg_iov = iov;
      msg.msg_iovlen = n_iov;
      msg.msg_control = control;
      msg.msg_controllen = sizeof control;
      const ssize_t n = ::recvmsg(socket_.native_handle(), &msg, MSG_DONTWAIT);
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return async_read_some(buffers, std::move(h));
      if (n < 0) return h(boost::beast::error_code(errno, boost::system::system_category()), std::size_t{0});
      if (n == 0) return h(boost::beast::error_code(boost::asio::error::eof), std::size_t{0});
      for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c))
        if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
          timespec ts;
          std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
          last_arrival_us_ = static_cast<long long>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
        }
      h(ec, static_cast<std::size_t>(n));
    });
  }

  // What Beast needs to tear the connection down and to close it on a timeout.
  friend void teardown(boost::beast::role_type role, StampedSocket& s, boost::beast::error_code& ec) {
    boost::beast::websocket::teardown(role, s.socket_, ec);
  }
  template <class Handler>
  friend void async_teardown(boost::beast::role_type role, StampedSocket& s, Handler&& handler) {
    boost::beast::websocket::async_teardown(role, s.socket_, std::forward<Handler>(handler));
  }
  friend void beast_close_socket(StampedSocket& s) {
    boost::beast::error_code ec;
    s.socket_.close(ec);
  }

 private:
  socket_type socket_;
  long long last_arrival_us_ = 0;
};

}  // namespace uwbfuse::bench
