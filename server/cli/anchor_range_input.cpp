#include "server/cli/anchor_range_input.h"

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "drivers/parsers/trek1000_parser.h"
#include "drivers/recording/jsonl_reader.h"
#include "server/cli/args.h"

namespace uwbfuse::cli {

namespace fs = std::filesystem;

namespace {

constexpr std::uintmax_t kProgressBytes = 16u << 20;  // inputs above this report progress

// Progress on stderr every 10 % of a large input.
struct Progress {
  std::uintmax_t total = 0;
  int next_decile = 1;
  void update(std::uintmax_t done, const Collected& c) {
    if (total < kProgressBytes) return;
    while (next_decile <= 10 && done * 10 >= next_decile * total) {
      std::fprintf(stderr, "%s: %d %% (%.1f of %.1f MB, %llu lines read, %llu anchor ranges)\n", c.command, next_decile * 10,
                   done / 1e6, total / 1e6, static_cast<unsigned long long>(c.lines),
                   static_cast<unsigned long long>(c.ranges));
      ++next_decile;
    }
  }
};

}  // namespace

namespace {

std::ifstream open_input(const std::string& path, Progress& progress) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + path + ": " + std::strerror(errno) + "; check the path (--in)");
  std::error_code ec;
  progress.total = fs::file_size(path, ec);
  if (ec) progress.total = 0;
  return in;
}

}  // namespace

void read_recording(const std::string& path, Collected& c) {
  Progress progress;
  std::ifstream in = open_input(path, progress);
  drivers::JsonlReader reader([&](const drivers::JsonlError& e) { c.skip(e.line, path, e.message); });
  const drivers::MeasurementSink sink = [&](const drivers::Measurement& m) {
    if (const auto* r = std::get_if<drivers::InterAnchorRange>(&m)) {
      c.add_range(reader.lines(), path, *r);
    } else if (const auto* a = std::get_if<drivers::AnchorPosition>(&m)) {
      c.anchor_line_z[a->id] = a->p.z();
      ++c.anchor_lines;
    } else if (c.other) {
      c.other(m);
    } else {
      ++c.ignored;  // range, imu, truth: not the survey's
    }
  };
  std::vector<char> chunk(1 << 20);
  std::uintmax_t done = 0;
  while (in) {
    in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
    const auto n = static_cast<std::size_t>(in.gcount());
    if (n == 0) break;
    reader.feed(reinterpret_cast<const std::uint8_t*>(chunk.data()), n, sink);
    done += n;
    c.lines = reader.lines();
    progress.update(done, c);
  }
  if (in.bad()) throw std::runtime_error("reading " + path + " failed: " + std::strerror(errno));
  reader.finish(sink);
  c.lines = reader.lines();
  c.ignored += reader.counters().ignored;  // line types the reader does not know
  c.ignored_what = "tag ranges, IMU, truth and unknown line types";
}

// A TREK1000 anchor's USB output (`ma` lines: A0-A1, A0-A2, A1-A2), line by line so that every
// skipped line is named.
void read_trek1000(const std::string& path, Collected& c) {
  Progress progress;
  std::ifstream in = open_input(path, progress);
  drivers::Trek1000Parser parser;
  std::string line;
  std::uintmax_t done = 0;
  std::uint64_t tag_lines = 0, other = 0;
  while (std::getline(in, line)) {
    done += line.size() + 1;
    ++c.lines;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    line.push_back('\n');
    const drivers::ParserCounters before = parser.counters();
    bool anchor_pairs = false, tag_ranges = false;
    parser.feed(reinterpret_cast<const std::uint8_t*>(line.data()), line.size(), [&](const drivers::Measurement& m) {
      if (const auto* r = std::get_if<drivers::InterAnchorRange>(&m)) {
        anchor_pairs = true;
        c.add_range(c.lines, path, *r);
      } else {
        tag_ranges = true;
      }
    });
    const drivers::ParserCounters& after = parser.counters();
    if (after.bad_frames > before.bad_frames) {
      line.pop_back();
      c.skip(c.lines, path, "not a complete TREK1000 report: \"" + line.substr(0, 80) + "\"");
    } else if (tag_ranges || (!anchor_pairs && line.rfind("mr ", 0) == 0)) {
      ++tag_lines;  // `mc` / `mr`: a tag's ranges (an untimed `mr` emits nothing)
    } else if (!anchor_pairs) {
      ++other;  // `me`, status text, an `ma` with no valid pair
    }
    progress.update(done, c);
  }
  if (in.bad()) throw std::runtime_error("reading " + path + " failed: " + std::strerror(errno));
  c.ignored = tag_lines + other;
  c.ignored_what = std::to_string(tag_lines) + " tag-range lines (mc, mr), " + std::to_string(other) + " other";
}


std::pair<std::string, std::string> parse_anchor_range_input(const std::string& in_spec, const char* reader) {
  std::string parser = "jsonl", path = in_spec;
  const std::string cmd = reader;
  if (const auto at = in_spec.find('@'); at != std::string::npos && !fs::exists(in_spec)) {
    parser = in_spec.substr(0, at);
    const std::string transport = in_spec.substr(at + 1);
    if (parser != "jsonl" && parser != "trek1000")
      throw UsageError("--in " + in_spec + ": " + cmd + " reads a recording (PATH or jsonl@file:PATH) or a TREK1000 " +
                       "capture (trek1000@file:PATH), not \"" + parser + "\"");
    if (transport.rfind("file:", 0) != 0 || transport.size() == 5)
      throw UsageError("--in " + in_spec + ": " + cmd + " reads files only: " + parser + "@file:PATH (record a live " +
                       "device first, e.g. with serve, then export-recording)");
    path = transport.substr(5);
  }
  return {parser, path};
}

void check_output_folder(const std::string& out_path) {
  const fs::path folder = fs::path(out_path).parent_path().empty() ? fs::path(".") : fs::path(out_path).parent_path();
  std::error_code ec;
  if (!fs::is_directory(folder, ec))
    throw std::runtime_error("cannot write " + out_path + ": the folder " + folder.string() + " does not exist (--out)");
  if (::access(folder.c_str(), W_OK) != 0)
    throw std::runtime_error("cannot write " + out_path + ": the folder " + folder.string() + " is not writable (--out)");
}

void write_file_atomically(const std::string& out_path, const std::string& text) {
  const std::string tmp = out_path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + out_path + ": check the folder exists and is writable (--out)");
    out << text;
    out.close();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw std::runtime_error("writing " + out_path + " failed (disk full?)");
    }
  }
  std::error_code ec;
  fs::rename(tmp, out_path, ec);
  if (ec) throw std::runtime_error("cannot write " + out_path + ": " + ec.message() + " (--out)");
}

double round_to(double v, int decimals) {
  const double scale = std::pow(10.0, decimals);
  return std::round(v * scale) / scale + 0.0;
}

std::string utc_now() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace uwbfuse::cli
