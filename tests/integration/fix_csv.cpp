#include "fix_csv.h"

#include <cmath>
#include <fstream>
#include <sstream>

namespace uwbfuse::test {

std::vector<std::vector<std::string>> parse_csv(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> row;
  std::string field;
  bool quoted = false, any = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') field += '"', ++i;
      else if (c == '"') quoted = false;
      else field += c;
    } else if (c == '"') {
      quoted = true;
      any = true;
    } else if (c == ',') {
      row.push_back(field), field.clear();
      any = true;
    } else if (c == '\n' || c == '\r') {
      if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
      if (any || !field.empty()) row.push_back(field);
      if (!row.empty()) rows.push_back(row);
      row.clear(), field.clear(), any = false;
    } else {
      field += c;
      any = true;
    }
  }
  if (any || !field.empty()) row.push_back(field), rows.push_back(row);
  return rows;
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<FixRow> fix_rows(const std::vector<std::vector<std::string>>& rows) {
  std::map<std::string, std::size_t> col;
  for (std::size_t i = 0; i < rows.at(0).size(); ++i) col[rows[0][i]] = i;
  std::vector<FixRow> out;
  for (std::size_t r = 1; r < rows.size(); ++r) {
    const auto& row = rows[r];
    out.push_back({row.at(col.at("source")), std::llround(std::stod(row.at(col.at("t"))) * 1e6),
                   std::stod(row.at(col.at("x"))), std::stod(row.at(col.at("y")))});
  }
  return out;
}

std::map<std::pair<std::string, long long>, std::pair<double, double>> fixes_by_key(
    const std::vector<std::vector<std::string>>& rows) {
  std::map<std::pair<std::string, long long>, std::pair<double, double>> out;
  for (const FixRow& f : fix_rows(rows)) out[{f.source, f.t_us}] = {f.x, f.y};
  return out;
}

}  // namespace uwbfuse::test
