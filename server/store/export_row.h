#pragma once
// One row of the CSV export (kExportColumns) as plain values: read from the statement in one pass
// (each column asked once), then formatted. Splitting the two lets the export read on one thread
// and format on another (read_ahead.h); the serial export does both on the same row.
#include <cstdint>
#include <string>
#include <string_view>

#include <sqlite3.h>

#include "fusion/types/measurements.h"

namespace uwbfuse::server::store {

struct ExportRow {
  std::int64_t id = 0, run = 0, ts = 0;
  std::int64_t ref_point = -1;  // < 0: none (NULL), as read_fix_row decodes it
  double t = 0, err = 0;        // NaN: unknown (NULL)
  double state[10] = {};        // x, y, z, sxx, syy, szz, sxy, vx, vy, vz (kColX..kColVz)
  bool fused = false;           // source: anything but "fused" is uwb, as read_fix_row decodes it
  fusion::FixQuality quality = fusion::FixQuality::Ok;  // decoded by stored_fix_quality, as read_fix_row
  // Where the tag is in the batch's text (ExportBatch::tags); unused by the serial export.
  std::uint32_t tag_offset = 0, tag_size = 0;
};

// Reads the row the statement (kFixSelectColumns) is positioned on. Returns the tag, which points
// into SQLite's memory and is valid until the statement steps or resets.
std::string_view read_export_row(sqlite3_stmt* s, ExportRow& row);

// Appends the row as append_csv_row(kExportColumns) writes the decoded fix (byte for byte:
// store_queries_test.cpp compares the two).
void append_export_row(std::string& out, const ExportRow& row, std::string_view tag);

}  // namespace uwbfuse::server::store
