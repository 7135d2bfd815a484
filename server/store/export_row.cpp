#include "server/store/export_row.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>

#include "server/store/fix_quality.h"
#include "server/store/fix_select.h"
#include "server/store/fixes_csv.h"
#include "server/store/shortest_double.h"

namespace uwbfuse::server::store {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double real(sqlite3_stmt* s, int col) {
  const double v = sqlite3_column_double(s, col);
  // NULL reads as 0.0, so only a zero needs its type asked (one call less per cell).
  return v == 0 && sqlite3_column_type(s, col) == SQLITE_NULL ? kNaN : v;
}

// The longest tag written into the row buffer; longer ones are appended on their own.
constexpr std::size_t kInlineTag = 128;

}  // namespace

std::string_view read_export_row(sqlite3_stmt* s, ExportRow& r) {
  r.id = sqlite3_column_int64(s, kColId);
  r.run = sqlite3_column_int64(s, kColRun);
  r.t = real(s, kColT);
  r.ts = sqlite3_column_int64(s, kColTs);
  const auto* source = reinterpret_cast<const char*>(sqlite3_column_text(s, kColSource));
  r.fused = source && std::strcmp(source, "fused") == 0;
  for (int col = kColX; col <= kColVz; ++col) r.state[col - kColX] = real(s, col);
  // As with the doubles, NULL reads as 0: only a 0 needs its type asked.
  r.ref_point = sqlite3_column_int64(s, kColRefPoint);
  if (r.ref_point == 0 && sqlite3_column_type(s, kColRefPoint) == SQLITE_NULL) r.ref_point = -1;
  r.err = real(s, kColErr);
  r.quality = stored_fix_quality(reinterpret_cast<const char*>(sqlite3_column_text(s, kColQuality)));
  // Text last: sqlite3_column_bytes after sqlite3_column_text gives the text's length.
  const auto* tag = reinterpret_cast<const char*>(sqlite3_column_text(s, kColTag));
  return {tag ? tag : "", static_cast<std::size_t>(sqlite3_column_bytes(s, kColTag))};
}

void append_export_row(std::string& out, const ExportRow& r, std::string_view tag) {
  // 16 numbers of at most 24 characters with their commas, a tag of up to kInlineTag characters
  // quoted and escaped (2n + 3), "fused", ",degraded", CRLF: under 700 bytes. The slack past that
  // is for the scratch bytes write_shortest_double may write past a number's end.
  char buf[704 + kShortestDoubleBufferSize];
  char* const end = buf + 704;
  char* p = buf;
  const auto integer = [&](std::int64_t v) { p = std::to_chars(p, end, v).ptr; };
  const auto number = [&](double v) {  // unknown (NaN) and non-finite values are empty cells
    if (std::isfinite(v)) p = write_shortest_double(p, v);
  };
  integer(r.id), *p++ = ',', integer(r.run), *p++ = ',', number(r.t), *p++ = ',', integer(r.ts), *p++ = ',';
  if (tag.size() <= kInlineTag) {
    p = write_csv_text(p, tag);
  } else {
    out.append(buf, p);
    append_csv_text(out, tag);
    p = buf;
  }
  *p++ = ',';
  const std::string_view src = r.fused ? "fused" : "uwb";
  p = std::copy(src.begin(), src.end(), p);
  for (const double v : r.state) *p++ = ',', number(v);
  *p++ = ',';
  if (r.ref_point >= 0) integer(r.ref_point);
  *p++ = ',';
  number(r.err);
  *p++ = ',';
  const std::string_view quality = fusion::to_string(r.quality);
  p = std::copy(quality.begin(), quality.end(), p);
  *p++ = '\r';
  *p++ = '\n';
  out.append(buf, p);
}

}  // namespace uwbfuse::server::store
