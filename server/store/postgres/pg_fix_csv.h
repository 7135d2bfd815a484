#pragma once
// The CSV export (fix_csv_export.h) of PgStore: a connection of its own, the selection frozen at
// the max id when opened (so an export during live writing ends), and one keyset query per chunk,
// so no transaction is held between chunks while a slow client reads.
#include <atomic>
#include <memory>
#include <optional>
#include <string>

#include "server/store/fix_csv_export.h"
#include "server/store/fix_filter.h"
#include "server/store/postgres/pg_conn.h"

namespace uwbfuse::server::store {

class PgFixCsvCursor final : public FixCsvExport {
 public:
  // `open_count` is incremented now and decremented on destruction (the store's export limit).
  PgFixCsvCursor(const std::string& uri, FixFilter filter, int rows_per_chunk, std::optional<FixKey> after,
                 std::shared_ptr<std::atomic<int>> open_count);
  ~PgFixCsvCursor() override;
  PgFixCsvCursor(const PgFixCsvCursor&) = delete;
  PgFixCsvCursor& operator=(const PgFixCsvCursor&) = delete;

  bool next(std::string& out) override;
  std::uint64_t rows_written() const override { return rows_; }

 private:
  std::shared_ptr<std::atomic<int>> open_count_;
  pg::Conn conn_;
  FixFilter filter_;
  std::string sql_;
  std::int64_t max_id_ = 0;
  int rows_per_chunk_;
  std::optional<FixKey> after_;
  bool done_ = false;
  std::uint64_t rows_ = 0;
};

}  // namespace uwbfuse::server::store
