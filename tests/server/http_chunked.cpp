// The streamed body's state machine (ChunkedWriter) driven as HttpSession drives it, without a
// socket: what it asks to write adds up to the handler's output, in chunks of about kChunkTarget,
// a handler returning empty pieces yields instead of spinning, and one that throws ends the body.
#include <catch2/catch.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "server/http/chunked_writer.h"

using namespace uwbfuse::server;
using namespace uwbfuse::server::http;
using Next = ChunkedWriter::Next;

namespace {

struct Driven {
  std::string body;
  std::vector<std::size_t> chunks;  // sizes of the chunks written
  int gathers = 0;
  int yields = 0;
  bool failed = false;
};

// What HttpSession does for each answer of next(), until the last chunk or the failure.
Driven drive(ChunkedWriter& w) {
  Driven d;
  for (int steps = 0; steps < 1'000'000; ++steps) {
    switch (w.next()) {
      case Next::gather:
        ++d.gathers;
        w.gather();
        break;
      case Next::write: {
        const auto chunk = w.take_chunk();
        d.chunks.push_back(chunk.size());
        d.body.append(chunk);
        break;
      }
      case Next::yield:
        ++d.yields;
        break;
      case Next::write_last:
        return d;
      case Next::failed:
        d.failed = true;
        return d;
    }
  }
  throw std::runtime_error("the writer never finished");
}

// 32 bytes, so that kCallsPerGather lines are more than kChunkTarget.
std::string line(int i) {
  std::string s = "line " + std::to_string(i);
  s.resize(31, ' ');
  return s + "\n";
}

HttpResponse csv_like(int lines, std::string first = "head\n") {
  HttpResponse res;
  res.content_type = "text/csv";
  res.body = std::move(first);
  auto n = std::make_shared<int>(0);
  res.next_chunk = [n, lines](std::string& out) {
    out += line(*n);
    return ++*n < lines;
  };
  return res;
}

std::string expected_csv(int lines) {
  std::string s = "head\n";
  for (int i = 0; i < lines; ++i) s += line(i);
  return s;
}

}  // namespace

TEST_CASE("a streamed body is written whole, the first body first, in chunks of about the target", "[http][chunked]") {
  const int lines = 8000;  // 250 KiB: several chunks
  ChunkedWriter w(csv_like(lines), 11, true, false);
  CHECK(w.header().chunked());
  CHECK(w.header()[boost::beast::http::field::content_type] == "text/csv");
  CHECK_FALSE(w.close_after());
  const auto d = drive(w);
  CHECK_FALSE(d.failed);
  CHECK(d.body == expected_csv(lines));
  REQUIRE(d.chunks.size() >= 3);
  for (std::size_t i = 0; i + 1 < d.chunks.size(); ++i) {
    CHECK(d.chunks[i] >= ChunkedWriter::kChunkTarget);       // gathered, not one line per write
    CHECK(d.chunks[i] < ChunkedWriter::kChunkTarget + 32);   // and less than one line over
  }
  CHECK(d.yields == 0);
}

TEST_CASE("a handler returning only empty pieces yields between bounded gathers", "[http][chunked]") {
  HttpResponse res;
  auto calls = std::make_shared<int>(0);
  const int empty_calls = 3 * ChunkedWriter::kCallsPerGather + 5;
  res.next_chunk = [calls, empty_calls](std::string& out) {
    if (++*calls <= empty_calls) return true;  // nothing yet
    out = "done";
    return false;
  };
  ChunkedWriter w(std::move(res), 11, true, false);
  const auto d = drive(w);
  CHECK(d.body == "done");
  CHECK(d.yields == 3);   // one per gather that found nothing
  CHECK(d.gathers == 4);  // each at most kCallsPerGather calls
  CHECK(d.chunks == std::vector<std::size_t>{4});
}

TEST_CASE("a handler that throws ends the stream as failed, with the reason", "[http][chunked]") {
  HttpResponse res;
  auto n = std::make_shared<int>(0);
  res.next_chunk = [n](std::string& out) -> bool {
    if (++*n > 3) throw std::runtime_error("disk I/O error");
    out = "x";
    return true;
  };
  ChunkedWriter w(std::move(res), 11, true, false);
  const auto d = drive(w);
  CHECK(d.failed);
  CHECK(d.body.empty());  // the failure came within the first gather: nothing was written
  CHECK(w.error() == "disk I/O error");
}

TEST_CASE("a streamed answer to HEAD or without keep-alive", "[http][chunked]") {
  ChunkedWriter head(csv_like(3), 11, true, true);
  CHECK(head.head_only());
  ChunkedWriter closing(csv_like(3), 11, false, false);
  CHECK(closing.close_after());
  CHECK(drive(closing).body == expected_csv(3));
}
