// `uwbfuse replay`: the server's engine offline on a recording, as fast as the CPU allows,
// deterministic: the same recording always gives the same CSV, byte for byte.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <string>

#include "drivers/recording/jsonl_reader.h"
#include "server/cli/args.h"
#include "server/cli/commands.h"
#include "server/cli/mirror_flags.h"
#include "server/pipeline/smoothed_fix_writer.h"
#include "server/pipeline/fix_fanout.h"
#include "server/pipeline/fusion_stage.h"
#include "server/pipeline/imu_files.h"
#include "server/pipeline/live_config.h"
#include "server/pipeline/tag_config_json.h"
#include "server/store/fixes_csv.h"

namespace uwbfuse::cli {

namespace {

// `--name on|off` (default: the engine's default).
bool on_off(Args& args, std::string_view name, bool fallback) {
  const auto v = args.take(name);
  if (!v) return fallback;
  if (*v == "on") return true;
  if (*v == "off") return false;
  throw UsageError("--" + std::string(name) + " takes on or off, not \"" + *v + "\"");
}

// The estimator variants the accuracy benchmark compares (tools/accuracy.py, docs/benchmarks.md).
fusion::TagConfig engine_options(Args& args) {
  fusion::TagConfig c;
  if (args.take("coupling"))
    throw UsageError("--coupling is gone: every filter now takes each raw range (the old \"tight\"); drop the option");
  c.zupt.enabled = on_off(args, "zupt", c.zupt.enabled);
  // The robust range weights (docs/fusion.md, "Robust ranges"): off, every range is taken at its
  // sigma and none is gated; the first-path power's inflation separately.
  if (!on_off(args, "robust", true)) {
    c.robust.huber_k = std::numeric_limits<double>::infinity();
    c.robust.reject_nu = std::numeric_limits<double>::infinity();
  }
  c.robust.use_first_path = on_off(args, "first-path", c.robust.use_first_path);
  c.estimate_range_offset = on_off(args, "range-offset", c.estimate_range_offset);
  // Per-anchor range biases (docs/fusion.md, "Per-anchor range biases"); prior sigma in m.
  c.estimate_anchor_biases = on_off(args, "anchor-bias", c.estimate_anchor_biases);
  c.init_sigma_anchor_bias = args.take_double("anchor-bias-sigma", c.init_sigma_anchor_bias, 1e-4, 1.0);
  c.use_imu = on_off(args, "imu", c.use_imu);
  // The IMU-to-UWB time offset as a state (docs/fusion.md, "Time offset").
  c.imu.estimate_time_offset = on_off(args, "imu-time-offset", c.imu.estimate_time_offset);
  c.tag_height = args.take_double("tag-height", c.tag_height, -pipeline::kMaxHeight, pipeline::kMaxHeight);
  // The mirror policy for coplanar anchors: where a track starts (docs/configuration.md).
  const MirrorFlags mirror = take_mirror_flags(args);
  if (mirror.anchor_plane_side) c.anchor_plane_side = *mirror.anchor_plane_side;
  if (mirror.floor_z) c.floor_z = *mirror.floor_z;
  // m: the UWB antenna in the IMU's body frame, for every tag (docs/fusion.md, "Lever arm").
  if (const auto l = args.take_triple("lever-arm", 10.0)) c.imu.lever_arm = fusion::Vec3((*l)[0], (*l)[1], (*l)[2]);
  return c;
}

// The fixes CSV must not replace a recording: truncating --out before reading --in would erase
// the input (the same file under two names, or a link), and a JSONL recording named by mistake
// is lost the same way.
void refuse_recording_as_output(const std::string& in_path, const std::string& out_path) {
  std::error_code ec;
  if (!std::filesystem::exists(out_path, ec)) return;
  if (std::filesystem::equivalent(in_path, out_path, ec))
    throw UsageError("--out " + out_path + " is the recording itself (--in): replay would overwrite its input; "
                     "name another file for the fixes CSV");
  std::ifstream f(out_path, std::ios::binary);
  std::string first;
  while (f && first.empty() && std::getline(f, first)) {
    const auto start = first.find_first_not_of(" \t\r");
    first = start == std::string::npos ? "" : first.substr(start);
  }
  if (!first.empty() && first.front() == '{' && first.find("\"type\"") != std::string::npos)
    throw UsageError("--out " + out_path + " exists and is a recording (its first line is a JSONL measurement): "
                     "replay writes a fixes CSV there; name another file, or delete it first");
}

}  // namespace

int run_replay(std::vector<std::string> argv) {
  Args args(std::move(argv));
  const std::string in_path = args.take_required("in");
  const std::string out_path = args.take_required("out");
  // --smooth: fixed-interval RTS smoothing of the fused fixes (docs/fusion.md, "Smoothing"),
  // in windows of at most --smooth-window-mb of filter nodes per tag.
  const bool smooth = args.take_flag("smooth");
  const double window_mb_given = args.take_double("smooth-window-mb", std::nan(""), 1.0, 65536.0);
  // IMU calibration and noise files, as `serve` takes them (docs/configuration.md).
  const std::optional<std::string> calib_dir = args.take("calib-dir");
  const std::optional<std::string> noise = args.take("noise");
  // --delays SITE.json: that configuration's "antenna_delays" subtracted from the ranges, as serve does.
  const std::optional<std::string> delays_file = args.take("delays");
  const fusion::TagConfig engine = engine_options(args);
  args.finish();
  if (!std::isnan(window_mb_given) && !smooth)
    throw UsageError("--smooth-window-mb only applies with --smooth: add --smooth, or drop it");
  const double smooth_window_mb = std::isnan(window_mb_given) ? 256.0 : window_mb_given;
  fusion::TagConfig engine_config = engine;
  std::optional<fusion::calibration::ImuCalibration> calibration;
  pipeline::AntennaDelays delays;
  try {
    if (delays_file) delays = pipeline::load_live_config(*delays_file).antenna_delays;
    if (noise) engine_config = pipeline::engine_config_with_noise(pipeline::split_file_list(*noise, "--noise"), engine);
    if (calib_dir) calibration = pipeline::load_calibration_dir(*calib_dir);
  } catch (const pipeline::ConfigError& e) {
    throw UsageError(e.what());
  }

  std::ifstream in(in_path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open the recording " + in_path + ": check the path (--in)");
  refuse_recording_as_output(in_path, out_path);
  std::error_code size_error;
  const auto total_bytes = std::filesystem::file_size(in_path, size_error);
  std::ofstream out(out_path, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error("cannot write " + out_path + ": check the folder exists and is writable (--out)");

  constexpr int kMaxReportedErrors = 20;
  std::uint64_t reported = 0;
  drivers::JsonlReader reader([&](const drivers::JsonlError& e) {
    if (reported++ < kMaxReportedErrors)
      std::fprintf(stderr, "replay: %s line %llu: %s (line skipped)\n", in_path.c_str(),
                   static_cast<unsigned long long>(e.line), e.message.c_str());
  });

  // The settings every tag is replayed with, in full (units in the key names): on stderr, so the
  // summary on stdout stays what scripts read.
  std::fprintf(stderr, "replay: estimator %s\n", pipeline::tag_config_json(engine_config).dump().c_str());
  pipeline::FusionStage stage(engine_config);
  if (calibration) stage.set_imu_calibration(*calibration);
  stage.set_antenna_delays(delays);
  if (!delays.empty()) std::fprintf(stderr, "replay: antenna delays %s\n", pipeline::to_json(delays).dump().c_str());
  std::string buf;
  buf.reserve(1 << 21);
  server::store::append_csv_header(buf, server::store::kReplayColumns);
  std::uint64_t fixes = 0;
  auto write_fix = [&](const std::string& tag, const fusion::Fix& fix) {
    server::store::append_csv_row(buf, server::store::kReplayColumns, pipeline::make_fix_record(0, tag, fix));
    ++fixes;
  };
  pipeline::SmoothedFixWriter smoothed(static_cast<std::size_t>(smooth_window_mb * 1e6), write_fix);
  if (smooth) stage.set_node_sinks([&](const std::string& tag) { return smoothed.sink_for(tag); });
  auto on_fix = [&](const std::string& tag, const fusion::Fix& fix) {
    if (smooth)
      smoothed.add(tag, fix);
    else
      write_fix(tag, fix);
  };
  const drivers::MeasurementSink sink = [&](const drivers::Measurement& m) { stage.feed(m, on_fix); };

  // Progress on stderr every 10 % for recordings large enough to take a moment.
  const bool show_progress = !size_error && total_bytes > (64u << 20);
  int next_decile = 1;
  std::uint64_t done_bytes = 0;
  std::vector<char> chunk(1 << 20);
  while (in) {
    in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
    const auto n = static_cast<std::size_t>(in.gcount());
    if (n == 0) break;
    reader.feed(reinterpret_cast<const std::uint8_t*>(chunk.data()), n, sink);
    done_bytes += n;
    if (buf.size() > (1u << 20)) {
      out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
      buf.clear();
    }
    if (show_progress && done_bytes * 10 >= next_decile * total_bytes) {
      std::fprintf(stderr, "replay: %d %% (%.1f of %.1f MB read, %llu fixes)\n", next_decile * 10,
                   done_bytes / 1e6, total_bytes / 1e6, static_cast<unsigned long long>(fixes));
      ++next_decile;
    }
  }
  if (in.bad()) throw std::runtime_error("reading " + in_path + " failed: " + std::strerror(errno));
  reader.finish(sink);
  if (smooth) smoothed.finish();
  out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
  out.close();
  if (!out) throw std::runtime_error("writing " + out_path + " failed (disk full?)");

  const auto& rc = reader.counters();
  const auto& fc = stage.counters();
  std::printf("replay: %llu lines, %llu measurements (%llu range epochs, %llu imu samples), %llu fixes -> %s\n",
              static_cast<unsigned long long>(reader.lines()), static_cast<unsigned long long>(rc.messages),
              static_cast<unsigned long long>(fc.range_epochs), static_cast<unsigned long long>(fc.imu_samples),
              static_cast<unsigned long long>(fixes), out_path.c_str());
  if (smooth)
    std::printf("replay: fused fixes smoothed (RTS) in %ld window(s), at most %.1f MB of filter nodes held"
                "%s\n",
                smoothed.windows(), smoothed.peak_bytes() / 1e6,
                smoothed.skipped_links() > 0 ? " (some links not smoothed: prediction not positive definite)" : "");
  if (rc.bad_frames > 0)
    std::printf("replay: %llu malformed lines skipped (the first %d are listed above)\n",
                static_cast<unsigned long long>(rc.bad_frames), kMaxReportedErrors);
  if (fc.unknown_anchor + fc.before_anchors + fc.out_of_order > 0)
    std::printf("replay: dropped %llu ranges to unknown anchors, %llu measurements before any anchor line, "
                "%llu out of time order\n",
                static_cast<unsigned long long>(fc.unknown_anchor), static_cast<unsigned long long>(fc.before_anchors),
                static_cast<unsigned long long>(fc.out_of_order));
  return 0;
}

}  // namespace uwbfuse::cli
