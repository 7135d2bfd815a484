#include "tests/fusion_twr/hanyang_static.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>

namespace uwbfuse::tests::twr {
namespace {

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) out.push_back(field);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

bool parse_double(const std::string& s, double& v) {
  try {
    std::size_t used = 0;
    v = std::stod(s, &used);
    return used > 0 && std::isfinite(v);
  } catch (const std::exception&) {
    return false;
  }
}

// The timestamps are written as floats ("-1482294179.0") but hold integers.
bool parse_ticks(const std::string& s, std::int64_t& v) {
  double d = 0;
  if (!parse_double(s, d) || d != std::floor(d) || std::fabs(d) > 9.0e15) return false;
  v = static_cast<std::int64_t>(d);
  return true;
}

// A 16-bit register value, written as a float ("14563.0").
bool parse_register(const std::string& s, std::uint16_t& v) {
  double d = 0;
  if (!parse_double(s, d) || d != std::floor(d) || d < 0 || d > 65535) return false;
  v = static_cast<std::uint16_t>(d);
  return true;
}

}  // namespace

HanyangFile read_hanyang_static_csv(const std::filesystem::path& path, bool los, double anchor_height_m,
                                    double horizontal_m) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path.string());
  HanyangFile f;
  f.path = path.string();
  f.los = los;
  f.anchor_height_m = anchor_height_m;
  f.horizontal_m = horizontal_m;
  f.truth_m = std::hypot(horizontal_m, anchor_height_m - 1.0);

  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(f.path + ": empty file");
  const auto header = split_csv(line);
  auto col = [&](const char* name) {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw std::runtime_error(f.path + ": no column '" + name + "'");
    return static_cast<std::size_t>(it - header.begin());
  };
  const std::size_t c_time = col("timestamp"), c_dist = col("Distance"), c_rssi = col("RSSI(dBm)"),
                    c_fp = col("RSSI_fp(dBm)"), c_ri = col("rtd_init"), c_rr = col("rtd_resp"),
                    c_arx = col("resp_rx_ts"), c_atx = col("poll_tx_ts"), c_btx = col("resp_tx_ts"),
                    c_brx = col("poll_rx_ts"), c_f1 = col("FirstPathAmp1"), c_f2 = col("FirstPathAmp2"),
                    c_f3 = col("FirstPathAmp3"), c_cir = col("Max Growth CIR"), c_pacc = col("Rx Preamble Count");

  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto v = split_csv(line);
    if (v.size() != header.size()) {  // trailer statistics or blank padding
      ++f.summary_lines;
      continue;
    }
    HanyangRow r;
    const bool ok = parse_double(v[c_time], r.host_time_s) && parse_double(v[c_dist], r.distance_fw_m) &&
                    parse_double(v[c_rssi], r.rssi_dbm) && parse_double(v[c_fp], r.rssi_fp_dbm) &&
                    parse_ticks(v[c_ri], r.rtd_init) && parse_ticks(v[c_rr], r.rtd_resp) &&
                    parse_ticks(v[c_arx], r.resp_rx) && parse_ticks(v[c_atx], r.poll_tx) &&
                    parse_ticks(v[c_btx], r.resp_tx) && parse_ticks(v[c_brx], r.poll_rx) &&
                    parse_register(v[c_f1], r.fp_ampl1) && parse_register(v[c_f2], r.fp_ampl2) &&
                    parse_register(v[c_f3], r.fp_ampl3) && parse_register(v[c_cir], r.cir_pwr) &&
                    parse_register(v[c_pacc], r.rxpacc);
    if (!ok) {
      ++f.bad_lines;
      continue;
    }
    if (f.rows.size() >= kMaxRowsPerFile)
      throw std::runtime_error(f.path + ": more than " + std::to_string(kMaxRowsPerFile) + " rows");
    f.rows.push_back(r);
  }
  return f;
}

std::vector<HanyangFile> load_hanyang_static(const std::filesystem::path& static_root) {
  namespace fs = std::filesystem;
  std::vector<HanyangFile> files;
  const std::regex height_re(R"(height_([0-9.]+)cm)"), dist_re(R"(([0-9.]+)m\.csv)");
  for (const bool los : {true, false}) {
    const fs::path cond = static_root / (los ? "LOS" : "NLOS");
    if (!fs::is_directory(cond)) continue;
    for (const auto& hdir : fs::directory_iterator(cond)) {
      std::smatch hm;
      const std::string hname = hdir.path().filename().string();
      if (!hdir.is_directory() || !std::regex_match(hname, hm, height_re)) continue;
      const double h = std::stod(hm[1]) / 100.0;
      for (const auto& fe : fs::directory_iterator(hdir.path())) {
        std::smatch dm;
        const std::string fname = fe.path().filename().string();
        if (!fe.is_regular_file() || !std::regex_match(fname, dm, dist_re)) continue;
        files.push_back(read_hanyang_static_csv(fe.path(), los, h, std::stod(dm[1])));
      }
    }
  }
  std::sort(files.begin(), files.end(), [](const HanyangFile& a, const HanyangFile& b) {
    if (a.los != b.los) return a.los;
    if (a.anchor_height_m != b.anchor_height_m) return a.anchor_height_m < b.anchor_height_m;
    return a.horizontal_m < b.horizontal_m;
  });
  return files;
}

}  // namespace uwbfuse::tests::twr
