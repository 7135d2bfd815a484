// Writes the paper scenario's fixes and truth as CSV so that the project's scorer can judge
// them exactly as it judges the server:
//   fusion_paper_harness --seed 1 --out DIR [--no-imu] [--tight|--loose] [--set NAME=VALUE ...]
//   python3 /work/shared/tools/score-fixes.py --truth DIR/truth.csv --stops DIR/fixes.csv
// It also prints its own stop statistics (same definition) per source, in cm.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "paper_run.h"

using namespace uwbfuse::fusion;

static bool set_param(sim::PaperScenarioConfig& sc, TagConfig& ec, const std::string& kv) {
  const auto eq = kv.find('=');
  if (eq == std::string::npos) return false;
  const std::string k = kv.substr(0, eq);
  const double v = std::atof(kv.c_str() + eq + 1);
  if (k == "range_sigma") sc.range_sigma = v;
  else if (k == "range_bias_sigma") sc.range_bias_sigma = v;
  else if (k == "tag_delay_error_ticks") sc.tag_antenna_delay_error_ticks = v;
  else if (k == "tag_delay_spread_ticks") sc.tag_antenna_delay_spread_ticks = v;
  else if (k == "nlos_probability") sc.nlos_probability = v;
  else if (k == "nlos_mean") sc.nlos_mean = v;
  else if (k == "dropout_probability") sc.dropout_probability = v;
  else if (k == "engine_range_sigma") ec.range_sigma = v;
  else if (k == "yaw_hypotheses") ec.yaw_hypotheses = static_cast<int>(v);
  else if (k == "noise_inflation") ec.ekf.noise_inflation = v;
  else if (k == "output_sigma") ec.output_sigma = v;
  else if (k == "estimate_range_offset") ec.estimate_range_offset = v != 0.0;
  else if (k == "ekf_range_sigma") ec.ekf.range_sigma = v;
  else if (k == "initial_yaw_deg") sc.initial_yaw_deg = v;
  else if (k == "quantization") sc.device_quantization = v != 0.0;
  else if (k.size() == 7 && k.starts_with("lever_") && k[6] >= 'x' && k[6] <= 'z') sc.lever_arm[k[6] - 'x'] = v;
  else if (k.size() == 14 && k.starts_with("engine_lever_") && k[13] >= 'x' && k[13] <= 'z')
    ec.ekf.lever_arm[k[13] - 'x'] = v;
  else return false;
  return true;
}

int main(int argc, char** argv) {
  sim::PaperScenarioConfig sc;
  TagConfig ec;
  std::string out;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--seed" && i + 1 < argc) sc.seed = std::strtoull(argv[++i], nullptr, 10);
    else if (a == "--out" && i + 1 < argc) out = argv[++i];
    else if (a == "--no-imu") ec.use_imu = false;
    else if (a == "--tight") ec.tight_coupling = true;
    else if (a == "--loose") ec.tight_coupling = false;
    else if (a == "--set" && i + 1 < argc && set_param(sc, ec, argv[i + 1])) ++i;
    else {
      std::fprintf(stderr, "usage: %s --seed N [--out DIR] [--no-imu] [--tight|--loose] [--set NAME=VALUE]\n", argv[0]);
      return 2;
    }
  }
  const testing::PaperRun run = testing::run_paper(sc, ec);
  if (!out.empty()) {
    FILE* f = std::fopen((out + "/fixes.csv").c_str(), "w");
    FILE* g = std::fopen((out + "/truth.csv").c_str(), "w");
    if (!f || !g) {
      std::fprintf(stderr, "cannot write to %s\n", out.c_str());
      return 1;
    }
    std::fprintf(f, "t,tag,source,x,y,z,sxx,syy,sxy\n");
    for (const Fix& x : run.fixes)
      std::fprintf(f, "%.3f,T0,%s,%.6f,%.6f,%.6f,%.3e,%.3e,%.3e\n", x.t, to_string(x.source), x.p.x(),
                   x.p.y(), x.p.z(), x.cov(0, 0), x.cov(1, 1), x.cov(0, 1));
    std::fprintf(g, "t,x,y,z\n");
    for (const auto& s : run.truth) std::fprintf(g, "%.3f,%.6f,%.6f,%.6f\n", s.t, s.p.x(), s.p.y(), s.p.z());
    std::fclose(f);
    std::fclose(g);
  }
  for (FixSource src : {FixSource::Uwb, FixSource::Fused}) {
    const auto e = testing::stop_errors(run, src);
    const auto s = stats::summarize(e);
    std::printf("%-5s n=%zu mean=%.2f cm max=%.2f cm rmse=%.2f cm p95=%.2f cm\n", to_string(src), s.n,
                100 * s.mean, 100 * s.max, 100 * s.rmse, 100 * s.cep95);
  }
  std::printf("range offset: true %.2f cm, estimated %s%.2f +- %.2f cm\n", 100 * run.true_range_offset,
              run.range_offset.estimated ? "" : "(not estimated) ", 100 * run.range_offset.c,
              100 * run.range_offset.sigma);
  std::printf("resets=%ld zupts=%ld uwb_failures=%ld bad_epochs=%ld bad_imu=%ld\n", run.counters.ekf_resets,
              run.counters.zupts, run.counters.uwb_failures, run.counters.bad_epochs, run.counters.bad_imu);
  return 0;
}
