#pragma once
// The input of the commands that read anchor-to-anchor ranges from a file (`uwbfuse survey`,
// `uwbfuse calibrate-delays`): a recording's `anchor_range` lines or a TREK1000 capture's `ma`
// lines, collected per pair, every skipped line named (the first 20 on stderr) and counted; and
// the output side they share: the folder check and the atomic write of a site file.
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "drivers/measurement.h"
#include "fusion/survey/survey_collector.h"

namespace uwbfuse::cli {

constexpr int kMaxReportedErrors = 20;

// What the input held, as the survey uses it.
struct Collected {
  explicit Collected(const char* name) : command(name) {}
  const char* command;                        // "survey", "calibrate-delays": the messages' prefix
  // Recordings only: every measurement that is not an anchor-to-anchor range or an anchor line
  // (tag ranges, IMU, truth), for a command that wants them; unset, they are counted as ignored.
  std::function<void(const drivers::Measurement&)> other;
  // The samples, in the collector shared with the live survey (fusion/survey/survey_collector.h):
  // anchors in order of first appearance, the total capped and the overflow counted.
  fusion::survey::SurveyCollector samples;
  std::map<std::string, double> anchor_line_z;               // `anchor` lines: id -> z, m
  std::uint64_t lines = 0, ranges = 0, anchor_lines = 0, ignored = 0, skipped = 0;
  std::string ignored_what;                   // what the ignored lines were
  std::map<std::string, std::uint64_t> skipped_why;

  void skip(std::uint64_t line, const std::string& input, const std::string& why) {
    if (skipped++ < kMaxReportedErrors)
      std::fprintf(stderr, "%s: %s line %llu: %s (line skipped)\n", command, input.c_str(), static_cast<unsigned long long>(line),
                   why.c_str());
    ++skipped_why[why.substr(0, why.find(':'))];
  }
  void add_range(std::uint64_t line, const std::string& input, const drivers::InterAnchorRange& r) {
    using fusion::survey::CollectResult;
    switch (samples.add(r.from, r.to, r.d)) {
      case CollectResult::Added: ++ranges; return;
      case CollectResult::SameAnchor:
        return skip(line, input, "an anchor ranged to itself: from and to are both " + r.from);
      case CollectResult::BadDistance: {
        char buf[96];
        std::snprintf(buf, sizeof buf, "distance out of range: d must be from 0 to %.0f m, got %g m", samples.max_range_m(),
                      r.d);
        return skip(line, input, buf);
      }
      case CollectResult::OverCap: return;  // counted by the collector, reported in the summary
    }
  }
};

// --in: a recording (PATH or jsonl@file:PATH) or a TREK1000 capture (trek1000@file:PATH):
// {parser, path}. Throws UsageError; `reader` starts its messages ("the survey").
std::pair<std::string, std::string> parse_anchor_range_input(const std::string& in_spec, const char* reader);
void read_recording(const std::string& path, Collected& c);
void read_trek1000(const std::string& path, Collected& c);

// Throws when `out_path`'s folder does not exist or is not writable (--out).
void check_output_folder(const std::string& out_path);
// Written beside the target and renamed over it: a failed write leaves no half file.
void write_file_atomically(const std::string& out_path, const std::string& text);
// v with `decimals` decimals (so the file reads 0.01338, not 0.013380000000000001), never -0.
double round_to(double v, int decimals);
// "2025-01-31T12:00:00Z"
std::string utc_now();

}  // namespace uwbfuse::cli
