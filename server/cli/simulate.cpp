// `uwbfuse simulate`: a recording of the simulated reference experiment. The kit's device bytes
// go through the real parsers and clock alignment, exactly as under `serve --sim`, so replaying
// the recording reproduces the live run's fixes.
#include <cstdio>
#include <fstream>

#include "drivers/recording/jsonl_writer.h"
#include "drivers/sim/paper_devices.h"
#include "server/cli/args.h"
#include "server/cli/commands.h"
#include "server/pipeline/kit_decoder.h"

namespace uwbfuse::cli {

int run_simulate(std::vector<std::string> argv) {
  Args args(std::move(argv));
  const std::string scenario = args.take_or("scenario", "paper");
  if (scenario != "paper") throw UsageError("--scenario: the only scenario is 'paper', got '" + scenario + "'");
  drivers::sim::PaperDevicesConfig config;
  config.scenario.seed = args.take_uint("seed", 1);
  // m: the tag's antenna in the IMU's body frame (the paper's: none); the truth is the antenna's.
  if (const auto l = args.take_triple("lever-arm", 10.0))
    config.scenario.lever_arm = fusion::Vec3((*l)[0], (*l)[1], (*l)[2]);
  const std::string out_path = args.take_required("out");
  args.finish();

  std::ofstream out(out_path, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error("cannot write " + out_path + ": check the folder exists and is writable (--out)");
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

}  // namespace uwbfuse::cli
