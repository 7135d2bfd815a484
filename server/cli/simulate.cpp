// `uwbfuse simulate`: a recording of a simulated run.
// - `--scenario paper` (the default): the reference experiment. The kit's device bytes go through
//   the real parsers and clock alignment, exactly as under `serve --sim`, so replaying the
//   recording reproduces the live run's fixes.
// - a site scenario (fusion/sim/site_scenario.h: ceiling-cart, drone, hall, corridor, handheld):
//   its measurements written as they are made, on the truth clock (the handheld's IMU stamps
//   offset from it by --imu-time-offset).
#include <cstdio>
#include <fstream>
#include <string>

#include "drivers/recording/jsonl_writer.h"
#include "drivers/sim/paper_devices.h"
#include "fusion/sim/site_scenario.h"
#include "server/cli/args.h"
#include "server/cli/commands.h"
#include "server/pipeline/kit_decoder.h"

namespace uwbfuse::cli {

namespace {

std::string scenario_list() {
  std::string s = "paper";
  for (const auto name : fusion::sim::site_kind_names()) s += ", " + std::string(name);
  return s;
}

// `--name on|off`.
bool on_off(Args& args, std::string_view name, bool fallback) {
  const auto v = args.take(name);
  if (!v) return fallback;
  if (*v == "on") return true;
  if (*v == "off") return false;
  throw UsageError("--" + std::string(name) + " takes on or off, not \"" + *v + "\"");
}

std::ofstream open_out(const std::string& path) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error("cannot write " + path + ": check the folder exists and is writable (--out)");
  return out;
}

int simulate_paper(Args& args) {
  drivers::sim::PaperDevicesConfig config;
  config.scenario.seed = args.take_uint("seed", 1);
  // m: the tag's antenna in the IMU's body frame (the paper's: none); the truth is the antenna's.
  if (const auto l = args.take_triple("lever-arm", 10.0))
    config.scenario.lever_arm = fusion::Vec3((*l)[0], (*l)[1], (*l)[2]);
  const std::string out_path = args.take_required("out");
  args.finish();

  std::ofstream out = open_out(out_path);
  drivers::JsonlWriter writer(out);
  drivers::sim::PaperDevices devices(config);
  for (const auto& a : devices.anchor_positions()) writer.write(drivers::Measurement{a});

  pipeline::KitDecoder decoder(devices);
  const drivers::MeasurementSink sink = [&](const drivers::Measurement& m) { writer.write(m); };
  drivers::sim::DeviceEvent event;
  while (devices.next(event)) decoder.feed(event, sink);
  out.close();
  if (!out) throw std::runtime_error("writing " + out_path + " failed (disk full?)");

  const auto& u = decoder.uwb_parser().counters();
  const auto& i = decoder.imu_parser().counters();
  std::printf("simulate: paper scenario, seed %llu, %.1f s simulated: %llu lines -> %s "
              "(trek1000: %llu bytes, %llu reports; sc-ahrs-100d2: %llu bytes, %llu frames)\n",
              static_cast<unsigned long long>(config.scenario.seed), devices.duration(),
              static_cast<unsigned long long>(writer.lines_written()), out_path.c_str(),
              static_cast<unsigned long long>(u.bytes), static_cast<unsigned long long>(u.messages),
              static_cast<unsigned long long>(i.bytes), static_cast<unsigned long long>(i.messages));
  return 0;
}

// Appended rather than "A" + to_string(k): GCC 12 warns falsely (-Wrestrict, PR 105651) on that.
std::string anchor_id(int k) {
  std::string id = "A";
  id += std::to_string(k);
  return id;
}

int simulate_site(fusion::sim::SiteKind kind, Args& args) {
  namespace sim = fusion::sim;
  sim::SiteScenarioConfig c = sim::default_site_config(kind);
  c.seed = args.take_uint("seed", c.seed);
  c.duration_s = args.take_double("duration", c.duration_s, 1.0, 86400.0);
  c.imu_enabled = on_off(args, "imu", c.imu_enabled);
  // s: IMU stamps = true time + offset (positive: late); the handheld's default is 0.03.
  c.imu.time_offset_s = args.take_double("imu-time-offset", c.imu.time_offset_s, -1.0, 1.0);
  // m/s^2 RMS of the motor vibration in the accelerometer (multirotor only; the drone's: 0.35).
  c.imu.vibration_accel_rms = args.take_double("vibration", c.imu.vibration_accel_rms, 0.0, 50.0);
  if (const auto l = args.take_triple("lever-arm", 10.0)) c.lever_arm = fusion::Vec3((*l)[0], (*l)[1], (*l)[2]);
  if (!on_off(args, "nlos", true)) {
    c.ranges.outlier_probability = 0.0;
    c.ranges.burst_rate_hz = 0.0;
    c.anchor_ranges.nlos_probability = 0.0;
  }
  c.anchor_ranges.enabled = on_off(args, "anchor-ranges", c.anchor_ranges.enabled);
  // --noise off: every sensor exact (offsets, lever arm, mounting and IMU timing stay).
  if (!on_off(args, "noise", true)) sim::make_noise_free(c);
  const std::string out_path = args.take_required("out");
  args.finish();

  std::ofstream out = open_out(out_path);
  drivers::JsonlWriter writer(out);
  sim::SiteScenario scenario(kind, c);
  const auto anchors = scenario.anchors();
  for (std::size_t k = 0; k < anchors.size(); ++k)
    writer.write(drivers::Measurement{drivers::AnchorPosition{anchor_id(static_cast<int>(k)), anchors[k]}});

  const std::string tag = "T0";
  std::uint64_t counts[4] = {};
  sim::SiteEvent ev;
  while (scenario.next(ev)) {
    ++counts[static_cast<int>(ev.kind)];
    switch (ev.kind) {
      case sim::SiteEvent::Kind::Truth:
        writer.write(drivers::Measurement{drivers::TruthPosition{ev.t, tag, ev.truth.p}});
        break;
      case sim::SiteEvent::Kind::Imu:
        writer.write(drivers::Measurement{drivers::ImuReport{ev.t, tag, ev.imu.acc, ev.imu.gyro}});
        break;
      case sim::SiteEvent::Kind::Range: {
        // One range per line, each at its own TDMA stamp: the reader makes one-range epochs.
        drivers::RangeReport r;
        r.t = ev.t;
        r.tag = tag;
        r.n = 1;
        r.ranges[0] = drivers::AnchorRange{anchor_id(ev.range.anchor), ev.range.d, ev.range.rssi, ev.range.fp_rssi};
        writer.write(drivers::Measurement{r});
        break;
      }
      case sim::SiteEvent::Kind::AnchorRange:
        writer.write(drivers::Measurement{drivers::InterAnchorRange{
            ev.t, anchor_id(ev.anchor_range.from), anchor_id(ev.anchor_range.to), ev.anchor_range.d}});
        break;
    }
  }
  out.close();
  if (!out) throw std::runtime_error("writing " + out_path + " failed (disk full?)");
  std::printf("simulate: %s scenario, seed %llu, %.1f s simulated: %llu lines -> %s "
              "(%zu anchors; %llu truth, %llu imu, %llu range, %llu anchor_range)\n",
              std::string(sim::to_string(kind)).c_str(), static_cast<unsigned long long>(c.seed),
              scenario.duration(), static_cast<unsigned long long>(writer.lines_written()), out_path.c_str(),
              anchors.size(), static_cast<unsigned long long>(counts[0]), static_cast<unsigned long long>(counts[1]),
              static_cast<unsigned long long>(counts[2]), static_cast<unsigned long long>(counts[3]));
  return 0;
}

}  // namespace

int run_simulate(std::vector<std::string> argv) {
  Args args(std::move(argv));
  const std::string scenario = args.take_or("scenario", "paper");
  if (scenario == "paper") return simulate_paper(args);
  const auto kind = fusion::sim::parse_site_kind(scenario);
  if (!kind) throw UsageError("--scenario: unknown scenario '" + scenario + "'; the scenarios are " + scenario_list());
  return simulate_site(*kind, args);
}

}  // namespace uwbfuse::cli
