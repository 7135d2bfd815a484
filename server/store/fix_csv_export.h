#pragma once
// A CSV export of a fix selection (the kExportColumns of fixes_csv.h), a chunk of rows per call:
// usable directly as HttpResponse::next_chunk. Each store has its own (FixCsvCursor for SQLite,
// PgFixCsvCursor for PostgreSQL); both write the same bytes for the same rows.
#include <cstdint>
#include <string>

namespace uwbfuse::server::store {

class FixCsvExport {
 public:
  virtual ~FixCsvExport() = default;
  // Appends up to a chunk of rows to `out`. Returns false (appending nothing) when the selection
  // is exhausted. Throws if the database fails mid-export, and returns false after that.
  virtual bool next(std::string& out) = 0;
  virtual std::uint64_t rows_written() const = 0;
};

}  // namespace uwbfuse::server::store
