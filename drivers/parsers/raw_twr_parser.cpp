#include "drivers/parsers/raw_twr_parser.h"

#include "drivers/parsers/text_lines.h"

#include <cmath>
#include <string>
#include <utility>

namespace uwbfuse::drivers {
namespace {

constexpr std::string_view kMarker = "twr,";
// The optional receive-diagnostics tail: the marker, the PRF and the five register values.
constexpr std::string_view kDiagMarker = "rxdiag";
constexpr int kDiagFields = 7;
constexpr int kMaxFields = 9 + kDiagFields + 1;   // + 1 to detect a surplus field

// Decimal or 0x-prefixed hex, strictly below `limit` (at most 2^40).
bool parse_uint(std::string_view s, std::uint64_t limit, std::uint64_t& out) {
  std::uint64_t v = 0;
  if (s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X')) {
    s.remove_prefix(2);
    if (s.size() > 10) return false;
    for (char c : s) {
      std::uint64_t digit;
      if (c >= '0' && c <= '9') digit = static_cast<std::uint64_t>(c - '0');
      else if (c >= 'a' && c <= 'f') digit = static_cast<std::uint64_t>(c - 'a' + 10);
      else if (c >= 'A' && c <= 'F') digit = static_cast<std::uint64_t>(c - 'A' + 10);
      else return false;
      v = (v << 4) | digit;
    }
  } else {
    if (s.empty() || s.size() > 13) return false;   // 2^40 - 1 has 13 digits
    for (char c : s) {
      if (c < '0' || c > '9') return false;
      v = v * 10 + static_cast<std::uint64_t>(c - '0');
    }
  }
  if (v >= limit) return false;
  out = v;
  return true;
}

bool parse_ticks(std::string_view s, std::uint64_t& out) { return parse_uint(s, dw1000::kTimestampModulo, out); }

bool parse_register(std::string_view s, std::uint64_t limit, std::uint16_t& out) {
  std::uint64_t v = 0;
  if (!parse_uint(s, limit, v)) return false;
  out = static_cast<std::uint16_t>(v);
  return true;
}

// f = the seven fields from the marker on: rxdiag,<prf MHz>,<fp_ampl1>,<fp_ampl2>,<fp_ampl3>,
// <cir_pwr>,<rxpacc>. FP_AMPL1..3 and CIR_PWR are 16-bit registers, RXPACC a 12-bit field; a
// reception always accumulates some preamble, so RXPACC = 0 is not a reading.
bool parse_diagnostics(const std::string_view* f, dw1000::RxDiagnostics& d) {
  if (f[0] != kDiagMarker) return false;
  if (f[1] == "16") d.prf = dw1000::Prf::Mhz16;
  else if (f[1] == "64") d.prf = dw1000::Prf::Mhz64;
  else return false;
  return parse_register(f[2], 1u << 16, d.fp_ampl1) && parse_register(f[3], 1u << 16, d.fp_ampl2) &&
         parse_register(f[4], 1u << 16, d.fp_ampl3) && parse_register(f[5], 1u << 16, d.cir_pwr) &&
         parse_register(f[6], 1u << 12, d.rxpacc) && d.rxpacc > 0;
}

bool is_id(std::string_view s) {
  if (s.empty() || s.size() > RawTwrParser::kMaxIdLength) return false;
  for (char c : s) {
    const bool ok = (c >= '0' && c <= '9') || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

}  // namespace

RawTwrParser::RawTwrParser(TwrDistanceFunction distance) : distance_(std::move(distance)) {}

void RawTwrParser::feed(const std::uint8_t* data, std::size_t size, const MeasurementSink& sink) {
  lines_.feed(data, size, counters_, [&](std::string_view line) { classify_line(line, sink); });
}

void RawTwrParser::classify_line(std::string_view line, const MeasurementSink& sink) {
  // Records are found by their marker wherever they start, so line noise before one costs only
  // the noise.
  std::size_t at = line.find(kMarker);
  if (at == std::string_view::npos) {
    if (is_printable_text(line)) ++counters_.ignored;   // comments ('#'), headers, other logger output
    else ++counters_.bad_frames;
    return;
  }
  if (!trim_blanks(line.substr(0, at)).empty()) ++counters_.resyncs;
  // Two exchanges run together (a lost newline) are split at the second marker.
  while (at != std::string_view::npos) {
    const std::size_t next = line.find(kMarker, at + kMarker.size());
    const std::string_view seg = line.substr(at, next == std::string_view::npos ? std::string_view::npos : next - at);
    if (!parse_exchange(trim_blanks(seg), sink)) ++counters_.bad_frames;
    at = next;
  }
}

bool RawTwrParser::parse_exchange(std::string_view seg, const MeasurementSink& sink) {
  std::array<std::string_view, kMaxFields> f;
  int n = 0;
  std::size_t start = 0;
  while (true) {
    const std::size_t end = seg.find(',', start);
    if (n == kMaxFields) return false;
    f[n++] = seg.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start);
    if (end == std::string_view::npos) break;
    start = end + 1;
  }
  // 7 or 9 fields of exchange, then the diagnostics tail or nothing.
  int exchange_fields = n;
  if (n > 7 && f[7] == kDiagMarker) exchange_fields = 7;
  else if (n > 9 && f[9] == kDiagMarker) exchange_fields = 9;
  const bool has_diag = exchange_fields != n;
  if ((exchange_fields != 7 && exchange_fields != 9) || (has_diag && n != exchange_fields + kDiagFields) ||
      f[0] != "twr" || !is_id(f[1]) || !is_id(f[2]))
    return false;
  RawTwrTimestamps ts;
  if (!parse_ticks(f[3], ts.poll_tx) || !parse_ticks(f[4], ts.poll_rx) || !parse_ticks(f[5], ts.resp_tx) ||
      !parse_ticks(f[6], ts.resp_rx))
    return false;
  if (exchange_fields == 9) {
    if (!parse_ticks(f[7], ts.final_tx) || !parse_ticks(f[8], ts.final_rx)) return false;
    ts.has_final = true;
  }
  dw1000::RxDiagnostics diag;
  if (has_diag && !parse_diagnostics(&f[exchange_fields], diag)) return false;
  const double d = distance_ ? distance_(ts) : kNaN;
  if (!std::isfinite(d)) {
    ++rejected_;
    return false;
  }
  RangeReport rep;
  rep.t = static_cast<double>(ts.poll_tx) / dw1000::kTickHz;
  rep.tag = std::string(f[1]);
  rep.n = 1;
  rep.ranges[0].anchor = std::string(f[2]);
  rep.ranges[0].d = d;
  if (has_diag) {
    rep.ranges[0].rssi = dw1000::rx_power_dbm(diag);
    rep.ranges[0].fp_rssi = dw1000::first_path_power_dbm(diag);
  }
  ++counters_.messages;
  sink(rep);
  return true;
}

}  // namespace uwbfuse::drivers
