#include "server/imu/rate_table.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace uwbfuse::imu {
namespace {

// Fields separated by whitespace and/or one comma. Returns false if any field is not a finite number.
bool parse_fields(std::string_view s, std::vector<double>& out) {
  out.clear();
  std::size_t i = 0;
  while (true) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r')) ++i;
    if (i == s.size()) return true;
    double v = 0;
    const char* begin = s.data() + i;
    if (*begin == '+') ++begin;  // from_chars refuses a leading '+'
    auto [end, ec] = std::from_chars(begin, s.data() + s.size(), v);
    if (ec != std::errc() || !std::isfinite(v)) return false;
    out.push_back(v);
    i = static_cast<std::size_t>(end - s.data());
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r')) ++i;
    if (i < s.size() && s[i] == ',') {
      ++i;
      while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r')) ++i;
      if (i == s.size()) return false;  // trailing comma: an empty field
    } else if (i < s.size() && end == s.data() + i) {
      return false;  // two things glued together, e.g. "1.5x"
    }
  }
}

bool looks_like_header(std::string_view s) {
  return std::any_of(s.begin(), s.end(),
                     [](char c) { return std::isalpha(static_cast<unsigned char>(c)) && c != 'e' && c != 'E'; });
}

}  // namespace

RateTableReader::RateTableReader(std::string name, bool has_time, LineError on_bad_line, LineError on_header)
    : name_(std::move(name)), has_time_(has_time), on_bad_line_(std::move(on_bad_line)), on_header_(std::move(on_header)) {}

void RateTableReader::add_line(std::string_view s) {
  ++t_.lines;
  if (auto hash = s.find('#'); hash != std::string_view::npos) s = s.substr(0, hash);
  if (s.find_first_not_of(" \t\r") == std::string_view::npos) return;
  auto bad = [&](const std::string& why) {
    ++t_.bad_lines;
    if (on_bad_line_) on_bad_line_(t_.lines, why);
  };
  if (!parse_fields(s, fields_)) {
    if (columns_ == 0 && !t_.header_skipped && looks_like_header(s)) {
      t_.header_skipped = true;
      if (on_header_) on_header_(t_.lines, "taken as a header");
    } else {
      bad("expected numbers separated by spaces or commas");
    }
    return;
  }
  if (columns_ == 0) {
    const std::size_t axes = fields_.size() - (has_time_ ? 1 : 0);
    if (fields_.size() < (has_time_ ? 2u : 1u) || axes > 3)
      throw std::runtime_error(name_ + " line " + std::to_string(t_.lines) + ": " + std::to_string(fields_.size()) +
                               " columns; expected " +
                               (has_time_ ? "time then 1 to 3 rates (or give the sample rate for rate columns only)"
                                          : "1 to 3 rate columns (a sample rate was given, so no time column)"));
    columns_ = fields_.size();
    t_.rates.resize(axes);
  }
  if (fields_.size() != columns_) {
    bad(std::to_string(fields_.size()) + " columns where the first data row had " + std::to_string(columns_));
    return;
  }
  if (t_.rates[0].size() >= kMaxRateSamples)
    throw std::runtime_error(name_ + ": more than " + std::to_string(kMaxRateSamples) +
                             " samples; split the recording (the limit bounds memory)");
  std::size_t k = 0;
  if (has_time_) t_.time.push_back(fields_[k++]);
  for (auto& axis : t_.rates) axis.push_back(fields_[k++]);
}

void RateTableReader::add_text(std::string_view text) {
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t nl = text.find('\n', pos);
    if (nl == std::string_view::npos) nl = text.size();
    add_line(text.substr(pos, nl - pos));
    pos = nl + 1;
  }
}

RateTable RateTableReader::finish() && {
  if (t_.rates.empty()) throw std::runtime_error(name_ + ": no data rows");
  return std::move(t_);
}

double rate_from_time(const std::vector<double>& time, const std::function<void(const std::string&)>& warn) {
  if (time.size() < 2) throw std::runtime_error("need at least two rows to derive the rate from the time column");
  std::vector<double> dt(time.size() - 1);
  for (std::size_t i = 0; i + 1 < time.size(); ++i) dt[i] = time[i + 1] - time[i];
  std::vector<double> sorted = dt;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
  const double median = sorted[sorted.size() / 2];
  if (!(median > 0))
    throw std::runtime_error("the time column does not increase (median step " + std::to_string(median) +
                             " s); give the sample rate if the first column is not time");
  std::size_t off = 0, backwards = 0;
  double largest_gap = 0;
  for (double d : dt) {
    if (std::abs(d - median) > 0.1 * median) ++off;
    if (d <= 0) ++backwards;
    largest_gap = std::max(largest_gap, d);
  }
  if (off > 0 && warn) {
    char buf[400];
    std::snprintf(buf, sizeof buf,
                  "%zu of %zu time steps (%.3f %%) differ from the median step %.6g s by more than 10 %% (%zu not "
                  "increasing, largest step %.6g s); Allan deviation assumes uniform sampling, so gaps and jitter "
                  "bias the long taus",
                  off, dt.size(), 100.0 * static_cast<double>(off) / static_cast<double>(dt.size()), median, backwards,
                  largest_gap);
    warn(buf);
  }
  return 1.0 / median;
}

}  // namespace uwbfuse::imu
