#include "server/store/fix_csv_cursor.h"

#include <algorithm>

namespace uwbfuse::server::store {

template <class OnRow>
int FixCsvCursor::read_chunk(OnRow&& on_row) {
  FixKey last;
  const int n = select_->read_rows(after_, rows_per_chunk_, [&](const Stmt& s) { last = on_row(s.raw()); });
  if (n > 0) after_ = last;
  return n;
}

FixCsvCursor::FixCsvCursor(const std::string& db_path, FixFilter filter, int rows_per_chunk,
                           std::optional<FixKey> after, std::shared_ptr<std::atomic<int>> open_count,
                           CsvExportMode mode)
    : open_count_(std::move(open_count)),
      // No mutex of its own: the calls come one at a time (the request's worker, then the network
      // layer's next_chunk calls, never two at once; pipelined, only the reader thread once it
      // runs), and a serialized connection took two mutex operations per column read (perf: the
      // largest single cost after SQLite's VM).
      db_(db_path, SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX),
      rows_per_chunk_(std::max(rows_per_chunk, 1)),
      after_(after) {
  sqlite3_busy_timeout(db_.raw(), 5000);
  std::int64_t max_id = 0;
  {  // finalized before the reader thread starts: the connection has no mutex
    auto s = db_.prepare("SELECT COALESCE(MAX(id), 0) FROM fixes");
    s.step();
    max_id = s.i64(0);
  }
  select_.emplace(db_, std::move(filter), max_id);
  if (mode == CsvExportMode::Pipelined) {
    read_ahead_.emplace([this](ExportBatch& b) {
      const int n = read_chunk([&](sqlite3_stmt* s) {
        ExportRow& row = b.rows.emplace_back();  // in place: the batch's rows are reused storage
        const std::string_view tag = read_export_row(s, row);
        row.tag_offset = static_cast<std::uint32_t>(b.tags.size());
        row.tag_size = static_cast<std::uint32_t>(tag.size());
        b.tags.append(tag);
        return FixKey{row.ts, row.id};
      });
      return n == rows_per_chunk_;
    });
  }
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
  int n = 0;
  try {
    if (!read_ahead_) {
      ExportRow row;
      n = read_chunk([&](sqlite3_stmt* s) {
        append_export_row(out, row, read_export_row(s, row));
        return FixKey{row.ts, row.id};
      });
    } else if (!read_ahead_->take([&](const ExportBatch& b) {
                 for (const ExportRow& row : b.rows) append_export_row(out, row, b.tag(row));
                 n = static_cast<int>(b.rows.size());
               })) {
      done_ = true;
    }
  } catch (...) {
    done_ = true;  // the statement or the reader is gone: later calls end the export
    throw;
  }
  rows_ += static_cast<std::uint64_t>(n);
  if (n < rows_per_chunk_) done_ = true;
  return n > 0;
}

}  // namespace uwbfuse::server::store
