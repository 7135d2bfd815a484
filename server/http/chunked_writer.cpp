#include "server/http/chunked_writer.h"

#include "server/http/rest_bridge.h"

namespace uwbfuse::server::http {
namespace bh = boost::beast::http;

ChunkedWriter::ChunkedWriter(HttpResponse&& res, unsigned version, bool keep_alive, bool head_only)
    : next_chunk_(std::move(res.next_chunk)), pending_(std::move(res.body)), head_only_(head_only) {
  head_.result(static_cast<bh::status>(res.status));
  head_.version(version);
  apply_rest_head(head_.base(), res);
  head_.keep_alive(keep_alive);
  head_.chunked(true);
  if (!next_chunk_) done_ = true;
}

ChunkedWriter::Next ChunkedWriter::next() {
  if (failed_) return Next::failed;
  if (!just_gathered_ && !done_ && pending_.size() < kChunkTarget) return Next::gather;
  just_gathered_ = false;
  if (!pending_.empty()) return Next::write;
  if (!done_) return Next::yield;
  return Next::write_last;
}

void ChunkedWriter::gather() {
  just_gathered_ = true;
  for (int calls = 0; !done_ && pending_.size() < kChunkTarget && calls < kCallsPerGather; ++calls) {
    piece_.clear();
    bool more = false;
    try {
      more = next_chunk_(piece_);
    } catch (const std::exception& e) {
      error_ = e.what();
      failed_ = true;
      return;
    } catch (...) {
      error_ = "unknown exception";
      failed_ = true;
      return;
    }
    pending_ += piece_;
    if (!more) done_ = true;
  }
}

std::string_view ChunkedWriter::take_chunk() {
  writing_.swap(pending_);
  pending_.clear();
  return writing_;
}

}  // namespace uwbfuse::server::http
