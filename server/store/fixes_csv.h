#pragma once
// RFC 4180 CSV for fixes: one writer, two column sets.
//  - Export (REST /api/v1/fixes.csv): id,run,t,ts,tag,source,x,y,z,sxx,syy,szz,sxy,vx,vy,vz,ref_point,err,quality
//  - Replay (`uwbfuse replay --out`):  t,tag,source,x,y,z,sxx,syy,szz,sxy,vx,vy,vz,quality
// New columns go last, so readers that take columns by position keep working.
// Rows end in CRLF as RFC 4180 says. Numbers are shortest round-trip (std::to_chars' bytes,
// written by write_shortest_double); unknown values (NaN, ref_point < 0) are empty cells. Text
// cells (tag) are quoted when they contain `,` `"` CR or LF, and defused against spreadsheet
// formula injection with a leading `'` when they start with = + - @ — numbers are never touched,
// so negative coordinates stay numeric.
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "server/store/fix_record.h"

namespace uwbfuse::server::store {

enum class FixColumn : std::uint8_t {
  Id, Run, T, Ts, Tag, Source, X, Y, Z, Sxx, Syy, Szz, Sxy, Vx, Vy, Vz, RefPoint, Err, Quality
};

inline constexpr FixColumn kExportColumns[] = {
    FixColumn::Id, FixColumn::Run, FixColumn::T, FixColumn::Ts, FixColumn::Tag, FixColumn::Source,
    FixColumn::X, FixColumn::Y, FixColumn::Z, FixColumn::Sxx, FixColumn::Syy, FixColumn::Szz,
    FixColumn::Sxy, FixColumn::Vx, FixColumn::Vy, FixColumn::Vz, FixColumn::RefPoint, FixColumn::Err,
    FixColumn::Quality};

inline constexpr FixColumn kReplayColumns[] = {
    FixColumn::T, FixColumn::Tag, FixColumn::Source, FixColumn::X, FixColumn::Y, FixColumn::Z,
    FixColumn::Sxx, FixColumn::Syy, FixColumn::Szz, FixColumn::Sxy, FixColumn::Vx, FixColumn::Vy,
    FixColumn::Vz, FixColumn::Quality};

using FixColumns = std::span<const FixColumn>;

const char* column_name(FixColumn c);

// Appends the header row.
void append_csv_header(std::string& out, FixColumns columns);
// Appends one row. `id` is used only by the Id column.
void append_csv_row(std::string& out, FixColumns columns, const FixRecord& fix, std::int64_t id = 0);

// Cell encoders, exposed for tests and other CSV writers.
void append_csv_text(std::string& out, std::string_view text);   // quoting + formula defusing
// The same cell written at `p`, for writers that build a row in a buffer: at most
// csv_text_max_size(text.size()) bytes. Returns the end.
char* write_csv_text(char* p, std::string_view text);
constexpr std::size_t csv_text_max_size(std::size_t n) { return 2 * n + 3; }  // "'…" with every char doubled
void append_csv_number(std::string& out, double v);             // empty when not finite
void append_csv_integer(std::string& out, std::int64_t v);

}  // namespace uwbfuse::server::store
