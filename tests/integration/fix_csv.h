#pragma once
// Fixes as CSV (the server's /api/v1/fixes.csv and `replay --out`), read by the integration
// tests with a reader of their own, independent of the server's writer.
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace uwbfuse::test {

// A minimal RFC 4180 reader (quoted fields, doubled quotes, CRLF or LF).
std::vector<std::vector<std::string>> parse_csv(const std::string& text);

std::string slurp(const std::filesystem::path& p);

// (source, t in microseconds) -> (x, y) of each fix in a CSV with a header row.
std::map<std::pair<std::string, long long>, std::pair<double, double>> fixes_by_key(
    const std::vector<std::vector<std::string>>& rows);

// The same, as a list in row order (several fixes may share a time: a burst of old lines).
struct FixRow {
  std::string source;
  long long t_us = 0;
  double x = 0, y = 0;
};
std::vector<FixRow> fix_rows(const std::vector<std::vector<std::string>>& rows);

}  // namespace uwbfuse::test
