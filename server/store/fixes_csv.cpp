#include "server/store/fixes_csv.h"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "server/store/shortest_double.h"

namespace uwbfuse::server::store {

const char* column_name(FixColumn c) {
  switch (c) {
    case FixColumn::Id: return "id";
    case FixColumn::Run: return "run";
    case FixColumn::T: return "t";
    case FixColumn::Ts: return "ts";
    case FixColumn::Tag: return "tag";
    case FixColumn::Source: return "source";
    case FixColumn::X: return "x";
    case FixColumn::Y: return "y";
    case FixColumn::Z: return "z";
    case FixColumn::Sxx: return "sxx";
    case FixColumn::Syy: return "syy";
    case FixColumn::Szz: return "szz";
    case FixColumn::Sxy: return "sxy";
    case FixColumn::Vx: return "vx";
    case FixColumn::Vy: return "vy";
    case FixColumn::Vz: return "vz";
    case FixColumn::RefPoint: return "ref_point";
    case FixColumn::Err: return "err";
    case FixColumn::Quality: return "quality";
  }
  return "?";
}

char* write_csv_text(char* p, std::string_view text) {
  const bool formula = !text.empty() &&
                       (text[0] == '=' || text[0] == '+' || text[0] == '-' || text[0] == '@');
  const bool quote = text.find_first_of(",\"\r\n") != std::string_view::npos;
  if (!quote && !formula) return std::copy(text.begin(), text.end(), p);  // the common case
  if (quote) *p++ = '"';
  if (formula) *p++ = '\'';
  for (char ch : text) {
    if (ch == '"') *p++ = '"';
    *p++ = ch;
  }
  if (quote) *p++ = '"';
  return p;
}

void append_csv_text(std::string& out, std::string_view text) {
  const std::size_t old = out.size();
  out.resize(old + csv_text_max_size(text.size()));
  out.resize(static_cast<std::size_t>(write_csv_text(out.data() + old, text) - out.data()));
}

void append_csv_number(std::string& out, double v) {
  if (!std::isfinite(v)) return;
  char buf[kShortestDoubleBufferSize];
  out.append(buf, write_shortest_double(buf, v));
}

void append_csv_integer(std::string& out, std::int64_t v) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

void append_csv_header(std::string& out, FixColumns columns) {
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (i) out.push_back(',');
    out += column_name(columns[i]);
  }
  out += "\r\n";
}

void append_csv_row(std::string& out, FixColumns columns, const FixRecord& f, std::int64_t id) {
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (i) out.push_back(',');
    switch (columns[i]) {
      case FixColumn::Id: append_csv_integer(out, id); break;
      case FixColumn::Run: append_csv_integer(out, f.run_id); break;
      case FixColumn::T: append_csv_number(out, f.t); break;
      case FixColumn::Ts: append_csv_integer(out, f.ts_ms); break;
      case FixColumn::Tag: append_csv_text(out, f.tag); break;
      case FixColumn::Source: out += fusion::to_string(f.source); break;
      case FixColumn::X: append_csv_number(out, f.p.x()); break;
      case FixColumn::Y: append_csv_number(out, f.p.y()); break;
      case FixColumn::Z: append_csv_number(out, f.p.z()); break;
      case FixColumn::Sxx: append_csv_number(out, f.sxx); break;
      case FixColumn::Syy: append_csv_number(out, f.syy); break;
      case FixColumn::Szz: append_csv_number(out, f.szz); break;
      case FixColumn::Sxy: append_csv_number(out, f.sxy); break;
      case FixColumn::Vx: append_csv_number(out, f.v.x()); break;
      case FixColumn::Vy: append_csv_number(out, f.v.y()); break;
      case FixColumn::Vz: append_csv_number(out, f.v.z()); break;
      case FixColumn::RefPoint:
        if (f.ref_point >= 0) append_csv_integer(out, f.ref_point);
        break;
      case FixColumn::Err: append_csv_number(out, f.err); break;
      case FixColumn::Quality: out += fusion::to_string(f.quality); break;
    }
  }
  out += "\r\n";
}

}  // namespace uwbfuse::server::store
