#pragma once
// A constant-memory CSV export of a fix selection, a chunk of rows per call: usable directly as
// HttpResponse::next_chunk. It owns its own read-only connection (multi-thread mode: the network
// layer may call it from its io thread, one call at a time) and a prepared statement that is reset
// after every chunk, so no read transaction is held between calls and the writer and checkpoints
// are never blocked by a slow client. The selection is frozen at construction (rows with
// id <= the max id then), so an export during live writing ends.
//
// Pipelined (the default), a reader thread of the cursor's own steps SQLite and copies each
// chunk's rows into one of two batches while the caller formats the previous one (read_ahead.h):
// on two cores the two halves of a row's cost overlap, for more CPU in total (the handoff). The
// reader resets the statement after each chunk as well, and stops when both batches wait for
// the caller, so a slow client still holds no read transaction. Serial, next() does both.
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "server/store/fix_csv_export.h"
#include "server/store/fix_select.h"
#include "server/store/fixes_csv.h"
#include "server/store/read_ahead.h"
#include "server/store/sqlite_db.h"

namespace uwbfuse::server::store {

enum class CsvExportMode { Serial, Pipelined };

class FixCsvCursor final : public FixCsvExport {
 public:
  // `open_count` (optional) is incremented now and decremented on destruction, so the store can
  // bound the number of concurrent exports.
  // `after`: start strictly after this (ts, id), as a page cursor does.
  FixCsvCursor(const std::string& db_path, FixFilter filter, int rows_per_chunk,
               std::optional<FixKey> after = std::nullopt,
               std::shared_ptr<std::atomic<int>> open_count = nullptr,
               CsvExportMode mode = CsvExportMode::Pipelined);
  // Pipelined: stops and joins the reader thread (it ends its current chunk first).
  ~FixCsvCursor() override;
  FixCsvCursor(const FixCsvCursor&) = delete;
  FixCsvCursor& operator=(const FixCsvCursor&) = delete;

  static std::string header();   // the export header row, CRLF-terminated

  // Appends up to rows_per_chunk rows to `out`. Returns false (appending nothing) when the
  // selection is exhausted. Throws SqliteError if the database fails mid-export (pipelined:
  // after the chunks read before the failure), and returns false after that.
  bool next(std::string& out) override;

  std::uint64_t rows_written() const override { return rows_; }

 private:
  // Reads the next chunk after after_, calling on_row(statement) for each row; returns the row
  // count. on_row returns the key of the row it read (the next chunk starts after the last).
  // A template (defined and used in the .cpp only): one indirect call less per row.
  template <class OnRow>
  int read_chunk(OnRow&& on_row);

  std::shared_ptr<std::atomic<int>> open_count_;
  Db db_;
  std::optional<FixSelect> select_;
  int rows_per_chunk_;
  std::optional<FixKey> after_;
  bool done_ = false;
  std::uint64_t rows_ = 0;
  std::optional<ReadAhead> read_ahead_;  // pipelined only; last: joined before the rest goes
};

}  // namespace uwbfuse::server::store
