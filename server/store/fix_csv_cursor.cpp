#include "server/store/fix_csv_cursor.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string_view>

#include "server/store/shortest_double.h"

namespace uwbfuse::server::store {
namespace {

// One export row (kExportColumns) formatted straight from the statement's columns: no FixRecord,
// no std::string per row, one append for the numbers on each side of the tag, doubles through
// write_shortest_double (std::to_chars' bytes at under half its cost). Byte for byte what
// append_csv_row(kExportColumns) writes for read_fix_row of the same row (store.csv tests compare
// the two); at a million rows per export the decode-then-format path cost twice the CPU.
void append_export_row(std::string& out, sqlite3_stmt* s) {
  // Up to 16 numbers of at most 24 characters with their commas, "fused", CRLF: under 400 bytes.
  // The slack past `end` is for the commas and CRLF, which are written unchecked, and for the
  // scratch bytes write_shortest_double may write past the number's end.
  char buf[512 + kShortestDoubleBufferSize];
  char* const end = buf + 512;
  char* p = buf;
  const auto integer = [&](int col) { p = std::to_chars(p, end, sqlite3_column_int64(s, col)).ptr; };
  const auto real = [&](int col) {  // NULL (= NaN when stored) and non-finite are empty cells
    const double v = sqlite3_column_double(s, col);
    // NULL reads as 0.0, so only a zero needs the type asked (one call less per cell).
    if (v == 0 && sqlite3_column_type(s, col) == SQLITE_NULL) return;
    if (std::isfinite(v)) p = write_shortest_double(p, v);
  };
  const auto comma = [&] { *p++ = ','; };
  integer(kColId), comma(), integer(kColRun), comma(), real(kColT), comma(), integer(kColTs), comma();
  out.append(buf, p);
  const auto* tag = reinterpret_cast<const char*>(sqlite3_column_text(s, kColTag));
  append_csv_text(out, std::string_view(tag ? tag : "", static_cast<std::size_t>(sqlite3_column_bytes(s, kColTag))));
  p = buf;
  comma();
  // As read_fix_row decodes it: anything but "fused" is uwb (the schema allows only the two).
  const auto* source = reinterpret_cast<const char*>(sqlite3_column_text(s, kColSource));
  const std::string_view src = source && std::string_view(source) == "fused" ? "fused" : "uwb";
  p = std::copy(src.begin(), src.end(), p);
  for (int col = kColX; col <= kColVz; ++col) comma(), real(col);
  comma();
  // As with the doubles, NULL reads as 0: only a 0 needs the type asked.
  if (const auto ref = sqlite3_column_int64(s, kColRefPoint);
      ref > 0 || (ref == 0 && sqlite3_column_type(s, kColRefPoint) != SQLITE_NULL))
    p = std::to_chars(p, end, ref).ptr;
  comma();
  real(kColErr);
  *p++ = '\r';
  *p++ = '\n';
  out.append(buf, p);
}

}  // namespace

FixCsvCursor::FixCsvCursor(const std::string& db_path, FixFilter filter, int rows_per_chunk,
                           std::optional<FixKey> after, std::shared_ptr<std::atomic<int>> open_count)
    : open_count_(std::move(open_count)),
      // No mutex of its own: the calls come one at a time (the request's worker, then the network
      // layer's next_chunk calls, never two at once), and a serialized connection took two mutex
      // operations per column read (perf: the largest single cost after SQLite's VM).
      db_(db_path, SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX),
      rows_per_chunk_(std::max(rows_per_chunk, 1)),
      after_(after) {
  sqlite3_busy_timeout(db_.raw(), 5000);
  auto s = db_.prepare("SELECT COALESCE(MAX(id), 0) FROM fixes");
  s.step();
  select_.emplace(db_, std::move(filter), s.i64(0));
  if (open_count_) ++*open_count_;  // last: a constructor that throws must not leave it counted
}

FixCsvCursor::~FixCsvCursor() {
  if (open_count_) --*open_count_;
}

std::string FixCsvCursor::header() {
  std::string h;
  append_csv_header(h, kExportColumns);
  return h;
}

bool FixCsvCursor::next(std::string& out) {
  if (done_) return false;
  std::int64_t last_ts = 0, last_id = 0;
  const int n = select_->read_rows(after_, rows_per_chunk_, [&](const Stmt& s) {
    append_export_row(out, s.raw());
    last_ts = s.i64(kColTs);
    last_id = s.i64(kColId);
  });
  if (n > 0) after_ = FixKey{last_ts, last_id};
  rows_ += static_cast<std::uint64_t>(n);
  if (n < rows_per_chunk_) done_ = true;
  return n > 0;
}

}  // namespace uwbfuse::server::store
