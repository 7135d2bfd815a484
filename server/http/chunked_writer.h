#pragma once
// The state machine of a streamed REST body (HttpResponse::next_chunk: the CSV export, long
// downloads), without I/O: the header to write, then chunks gathered from the handler to about
// kChunkTarget bytes each, then the last chunk. HttpSession asks next() after the header, after
// each chunk and after each gather, and does what it says; gather() runs on a REST worker, since
// next_chunk reads the database.
//
// Threads: one owner at a time. The session's strand calls next() and take_chunk(); while a
// gather() it asked for is running on a worker, the strand does not touch the writer.
#include <boost/beast/http/empty_body.hpp>
#include <boost/beast/http/message.hpp>
#include <boost/beast/http/serializer.hpp>
#include <cstddef>
#include <functional>
#include <string>
#include <string_view>

#include "server/http/rest_types.h"

namespace uwbfuse::server::http {

class ChunkedWriter {
 public:
  // Chunks are gathered to about this size, so a handler producing one line per call does not
  // cost one socket write per line.
  static constexpr std::size_t kChunkTarget = 64 * 1024;
  // next_chunk calls per gather at most, so a handler returning empty pieces cannot hold a worker.
  static constexpr int kCallsPerGather = 4096;

  enum class Next {
    gather,      // run gather() on a worker, then ask again
    write,       // write take_chunk() as one chunk, then ask again
    yield,       // only empty pieces so far: let others run (post to the strand), then ask again
    write_last,  // write the last chunk: the body is complete
    failed,      // the handler threw: close without the last chunk, so the client sees it cut short
  };

  // `res.body` is sent first, then what `res.next_chunk` produces. `head_only` (HEAD): the header
  // alone; the session writes it and stops.
  ChunkedWriter(HttpResponse&& res, unsigned version, bool keep_alive, bool head_only);

  boost::beast::http::response_serializer<boost::beast::http::empty_body>& header_serializer() { return serializer_; }
  const boost::beast::http::response<boost::beast::http::empty_body>& header() const { return head_; }
  bool head_only() const { return head_only_; }
  // After the last chunk (or the header of a HEAD): the connection closes rather than reads on.
  bool close_after() const { return head_.need_eof(); }

  Next next();
  // On a REST worker: calls next_chunk until about kChunkTarget bytes are pending, the body ends,
  // it throws (then `error` says why) or kCallsPerGather calls were made.
  void gather();
  // The bytes of the chunk to write now; they stay valid until the next take_chunk().
  std::string_view take_chunk();
  const std::string& error() const { return error_; }

 private:
  boost::beast::http::response<boost::beast::http::empty_body> head_;
  boost::beast::http::response_serializer<boost::beast::http::empty_body> serializer_{head_};
  std::function<bool(std::string&)> next_chunk_;
  std::string pending_;  // gathered for the next chunk
  std::string piece_;    // what one next_chunk call appends
  std::string writing_;  // the chunk on the wire
  std::string error_;
  bool head_only_ = false;
  bool done_ = false;           // next_chunk returned false
  bool failed_ = false;         // next_chunk threw
  bool just_gathered_ = false;  // next() follows a gather(): send what it found
};

}  // namespace uwbfuse::server::http
