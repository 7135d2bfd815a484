#include "server/imu/imu_jobs.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <initializer_list>
#include <stdexcept>
#include <tuple>

#include "fusion/calibration/multi_position.h"
#include "server/cli/calibrate_imu_text.h"
#include "server/imu/allan_report.h"
#include "server/imu/calibration_report.h"
#include "server/imu/rate_table.h"
#include "server/os/thread_role.h"
#include "server/os/wall_clock.h"

namespace uwbfuse::imu {

using nlohmann::json;
using server::api::ControlAnswer;
using server::api::ControlError;
namespace cal = fusion::calibration;

namespace {

constexpr std::size_t kMaxNameChars = 200;

// Thrown from a progress report when the server stops: the job ends there.
struct Abandoned : std::runtime_error {
  Abandoned() : std::runtime_error("the server stopped before the job finished; start it again") {}
};

ControlError invalid(const std::string& message) { return ControlError{400, "bad_body", message}; }

// A file's text: a required string field.
std::optional<ControlError> file_field(const json& body, const char* field, const char* what, const std::string*& out) {
  if (!body.contains(field) || !body[field].is_string())
    return invalid(std::string(field) + ": required: the text of the " + what + " file, as a JSON string");
  out = body[field].get_ptr<const std::string*>();
  if (out->find_first_not_of(" \t\r\n") == std::string::npos)
    return invalid(std::string(field) + ": the " + what + " file is empty");
  return std::nullopt;
}

// The file's name for messages and the report: `field` if given, else `fallback`.
std::optional<ControlError> name_field(const json& body, const char* field, const std::string& fallback, std::string& out) {
  out = fallback;
  if (!body.contains(field)) return std::nullopt;
  if (!body[field].is_string() || body[field].get<std::string>().size() > kMaxNameChars)
    return invalid(std::string(field) + ": expected the file's name, a string of at most 200 characters");
  if (!body[field].get<std::string>().empty()) out = body[field].get<std::string>();
  return std::nullopt;
}

std::optional<ControlError> number_field(const json& body, const char* field, double lo, double hi, const char* unit,
                                         double& out) {
  if (!body.contains(field)) return std::nullopt;
  const json& v = body[field];
  if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < lo || v.get<double>() > hi) {
    char buf[160];
    std::snprintf(buf, sizeof buf, ": expected a number of %s from %g to %g, got ", unit, lo, hi);
    return invalid(field + std::string(buf) + v.dump());
  }
  out = v.get<double>();
  return std::nullopt;
}

std::optional<ControlError> word_field(const json& body, const char* field, std::initializer_list<const char*> words,
                                       std::string& out) {
  if (!body.contains(field)) return std::nullopt;
  const json& v = body[field];
  for (const char* w : words)
    if (v.is_string() && v.get<std::string>() == w) {
      out = w;
      return std::nullopt;
    }
  std::string list;
  for (const char* w : words) list += (list.empty() ? "\"" : ", \"") + std::string(w) + "\"";
  return invalid(std::string(field) + ": expected one of " + list + ", got " + v.dump().substr(0, 80));
}

// Collects the first malformed lines of a file for the 400.
struct LineErrors {
  explicit LineErrors(std::string name) : file(std::move(name)) {}
  std::string file;
  std::uint64_t count = 0;
  std::string text;
  void add(std::uint64_t line, const std::string& what) {
    if (count++ < ImuJobs::kReportedLineErrors)
      text += (text.empty() ? "" : "; ") + std::string("line ") + std::to_string(line) + ": " + what;
  }
  std::optional<ControlError> error(const char* expected) const {
    if (count == 0) return std::nullopt;
    std::string more = count > ImuJobs::kReportedLineErrors
                           ? " (" + std::to_string(count) + " malformed lines in all)"
                           : "";
    return invalid(file + ": " + text + more + ". " + expected + "; fix or remove these lines and upload again");
  }
};

constexpr const char* kTriadRows = "Each row is `t x y z` (time in s, then the three axes), separated by spaces or commas";
constexpr const char* kRateRows =
    "Each row is 1 to 3 rate columns, after a time column (s) unless rate_hz is given, separated by spaces or commas";

}  // namespace

struct ImuJobs::Job {
  std::int64_t id = 0;
  std::string kind;
  std::string state = "queued";  // queued | running | done | failed
  std::string stage = "queued";
  double progress = 0.0;
  std::int64_t created_ts = 0;  // ms since the Unix epoch
  std::chrono::steady_clock::time_point started{}, ended{};
  json inputs, warnings = json::array();
  json result;
  std::string error;
  Work work;
};

ImuJobs::ImuJobs() : worker_([this] { run(); }) {}

ImuJobs::~ImuJobs() {
  {
    std::lock_guard lock(mu_);
    stopping_.store(true);
  }
  cv_.notify_all();
  worker_.join();
}

ControlError ImuJobs::busy_error() const {
  for (const auto& j : jobs_)
    if (j->state == "queued" || j->state == "running") {
      char pct[16];
      std::snprintf(pct, sizeof pct, "%.0f %%", 100.0 * j->progress);
      return ControlError{409, "conflict",
                          "an IMU job is running (job " + std::to_string(j->id) + ", " + j->kind + ", " + pct +
                              " done): one runs at a time; wait for it to finish (GET /api/v1/imu/jobs/" +
                              std::to_string(j->id) + ") and start again"};
    }
  return ControlError{409, "conflict", "an IMU job is running; wait for it to finish and start again"};
}

std::optional<ControlError> ImuJobs::refuse_if_busy() {
  std::lock_guard lock(mu_);
  if (!busy_) return std::nullopt;
  ++counters_.refused_busy;
  return busy_error();
}

ControlError ImuJobs::refused_invalid(ControlError e) {
  std::lock_guard lock(mu_);
  ++counters_.refused_invalid;
  return e;
}

ControlAnswer ImuJobs::submit(const char* kind, json inputs, Work work) {
  std::lock_guard lock(mu_);
  if (busy_) {
    ++counters_.refused_busy;
    return busy_error();
  }
  auto j = std::make_shared<Job>();
  j->id = next_id_++;
  j->kind = kind;
  j->created_ts = server::os::wall_clock_ms();
  j->inputs = std::move(inputs);
  j->work = std::move(work);
  jobs_.push_back(j);
  while (jobs_.size() > kKeptJobs) jobs_.pop_front();  // the new one is last; all before it are finished
  pending_ = j;
  busy_ = true;
  ++counters_.started;
  cv_.notify_all();
  return status_json(*j);
}

ControlAnswer ImuJobs::start_calibration(const json& body) {
  // Before the files are parsed: a busy server should not spend a second on them.
  if (auto e = refuse_if_busy()) return *e;
  auto refuse = [this](ControlError e) -> ControlAnswer { return refused_invalid(std::move(e)); };
  const std::string *acc_text = nullptr, *gyro_text = nullptr;
  std::string acc_name, gyro_name;
  if (auto e = file_field(body, "acc", "accelerometer", acc_text)) return refuse(*e);
  if (auto e = file_field(body, "gyro", "gyroscope", gyro_text)) return refuse(*e);
  if (auto e = name_field(body, "acc_name", "acc", acc_name)) return refuse(*e);
  if (auto e = name_field(body, "gyro_name", "gyro", gyro_name)) return refuse(*e);
  cal::MultiPositionConfig cfg;
  double min_samples = cfg.min_interval_samples;
  if (auto e = number_field(body, "g_m_s2", kMinG, kMaxG, "m/s^2", cfg.g)) return refuse(*e);
  if (auto e = number_field(body, "init_static_s", kMinInitStatic, kMaxInitStatic, "s", cfg.init_static_s))
    return refuse(*e);
  if (auto e = number_field(body, "min_interval_samples", kMinIntervalSamples, kMaxIntervalSamples, "samples",
                            min_samples))
    return refuse(*e);
  if (min_samples != std::floor(min_samples)) return refuse(invalid("min_interval_samples: expected a whole number of samples"));
  cfg.min_interval_samples = static_cast<int>(min_samples);
  if (body.contains("acc_use_means")) {
    if (!body["acc_use_means"].is_boolean())
      return refuse(invalid("acc_use_means: expected true (fit the static intervals' means) or false"));
    cfg.acc_use_means = body["acc_use_means"].get<bool>();
  }
  std::string select = "rms";
  if (auto e = word_field(body, "select", {"rms", "cost"}, select)) return refuse(*e);
  cfg.selection = select == "rms" ? cal::KSelection::MinRms : cal::KSelection::MinTotalCost;

  auto acc = std::make_shared<cal::TriadSeries>();
  auto gyro = std::make_shared<cal::TriadSeries>();
  for (auto [text, series, name, field] : {std::tuple{acc_text, acc.get(), &acc_name, "acc"},
                                           std::tuple{gyro_text, gyro.get(), &gyro_name, "gyro"}}) {
    LineErrors errors{std::string(field) + " (" + *name + ")"};
    cli::calib_text::RowCounters counters;
    try {
      cli::calib_text::parse_rows(*text, *series, counters,
                                  [&](const cli::calib_text::RowError& e) { errors.add(e.line, e.message); });
    } catch (const std::exception& e) {
      return refuse(invalid(errors.file + ": " + e.what()));
    }
    if (auto e = errors.error(kTriadRows)) return refuse(*e);
    if (series->size() < 2)
      return refuse(invalid(errors.file + ": " + std::to_string(series->size()) + " samples; a calibration needs a recording of "
                            "several minutes (" + kTriadRows + ")"));
  }
  json inputs = {{"acc", acc_name}, {"gyro", gyro_name}, {"acc_samples", acc->size()}, {"gyro_samples", gyro->size()}};
  const CalibrationInputs names{acc_name, gyro_name, acc->size(), gyro->size(), select};
  return submit("calibration", std::move(inputs), [acc, gyro, cfg, names](const Report& report) {
    const auto res = cal::calibrate_multi_position(*acc, *gyro, cfg, {}, report);
    return json{{"report", calibration_report(res, cfg, names)},
                {"acc_calib", cli::calib_text::format_calib(res.calib.acc)},
                {"gyro_calib", cli::calib_text::format_calib(res.calib.gyro)}};
  });
}

ControlAnswer ImuJobs::start_allan(const json& body) {
  if (auto e = refuse_if_busy()) return *e;
  auto refuse = [this](ControlError e) -> ControlAnswer { return refused_invalid(std::move(e)); };
  const std::string* text = nullptr;
  std::string name;
  if (auto e = file_field(body, "rates", "rate", text)) return refuse(*e);
  if (auto e = name_field(body, "name", "rates", name)) return refuse(*e);
  AllanSettings settings;
  settings.input_name = name;
  settings.rate_label = "rate_hz";
  if (body.contains("rate_hz")) {
    double hz = 0;
    if (auto e = number_field(body, "rate_hz", 1e-6, 1e6, "Hz", hz)) return refuse(*e);
    settings.rate_hz = hz;
  }
  std::string sensor = "gyro", units = "rad", taus = "octave";
  if (auto e = word_field(body, "sensor", {"gyro", "accel"}, sensor)) return refuse(*e);
  if (auto e = word_field(body, "units", {"rad", "deg"}, units)) return refuse(*e);
  if (auto e = word_field(body, "taus", {"octave", "decade", "all"}, taus)) return refuse(*e);
  if (sensor == "accel" && units != "rad")
    return refuse(invalid("units: applies to gyroscope data (rad/s or deg/s); accelerometer input is m/s^2"));
  settings.gyro = sensor == "gyro";
  settings.deg = units == "deg";
  settings.grid = *fusion::allan::parse_tau_grid(taus);

  LineErrors errors{"rates (" + name + ")"};
  auto table = std::make_shared<RateTable>();
  try {
    RateTableReader reader(errors.file, !settings.rate_hz, [&](std::uint64_t line, const std::string& what) {
      errors.add(line, what);
    });
    reader.add_text(*text);
    *table = std::move(reader).finish();
  } catch (const std::exception& e) {
    return refuse(invalid(e.what() + std::string(". ") + kRateRows));
  }
  if (auto e = errors.error(kRateRows)) return refuse(*e);
  const std::size_t n = table->rates[0].size();
  if (n < 3) return refuse(invalid(errors.file + ": " + std::to_string(n) + " samples; the Allan deviation needs at least 3"));
  if (settings.grid == fusion::allan::TauGrid::All && n > kMaxSamplesAllGrid)
    return refuse(invalid("taus: \"all\" costs N^2/4 steps and is limited to " + std::to_string(kMaxSamplesAllGrid) +
                          " samples (the file has " + std::to_string(n) + "); use \"decade\""));
  json warnings = json::array();
  if (!settings.rate_hz) {
    try {
      settings.rate_hz = rate_from_time(table->time, [&](const std::string& w) { warnings.push_back(w); });
      settings.rate_label = "median time step";
    } catch (const std::exception& e) {
      return refuse(invalid(errors.file + ": " + e.what() + " (rate_hz)"));
    }
  }
  json inputs = {{"name", name}, {"samples", n}, {"axes", table->rates.size()}, {"sample_rate_hz", *settings.rate_hz},
                 {"sensor", sensor}, {"units", units}, {"taus", taus}};
  auto answer = submit("allan", std::move(inputs), [table, settings](const Report& report) {
    const std::size_t axes = table->rates.size();
    auto out = analyse_allan(std::move(*table), settings, [&](double f) {
      const auto axis = std::min<std::size_t>(axes, static_cast<std::size_t>(f * static_cast<double>(axes)) + 1);
      report("Allan deviation, axis " + std::to_string(axis) + " of " + std::to_string(axes), f);
    });
    return json{{"report", std::move(out.doc)}, {"csv", std::move(out.csv)}};
  });
  if (std::holds_alternative<json>(answer) && !warnings.empty()) {
    std::lock_guard lock(mu_);
    for (auto& j : jobs_)
      if (j->id == std::get<json>(answer)["id"].get<std::int64_t>()) j->warnings = warnings;
    std::get<json>(answer)["warnings"] = warnings;
  }
  return answer;
}

void ImuJobs::run() {
  server::os::set_thread_role("uwbfuse-imu", server::os::ThreadRole::Normal);
  for (;;) {
    std::shared_ptr<Job> j;
    {
      std::unique_lock lock(mu_);
      cv_.wait(lock, [&] { return stopping_.load() || pending_; });
      if (stopping_.load()) return;
      j = std::move(pending_);
      j->state = "running";
      j->stage = "starting";
      j->started = std::chrono::steady_clock::now();
    }
    const Report report = [this, j](const std::string& stage, double fraction) {
      if (stopping_.load()) throw Abandoned();
      std::lock_guard lock(mu_);
      j->stage = stage;
      j->progress = std::clamp(fraction, j->progress, 1.0);  // never backwards
    };
    json result;
    std::string error;
    try {
      result = j->work(report);
    } catch (const std::exception& e) {
      error = e.what();
    }
    std::lock_guard lock(mu_);
    j->work = nullptr;  // frees the parsed files
    j->ended = std::chrono::steady_clock::now();
    if (error.empty()) {
      j->state = "done";
      j->stage = "done";
      j->progress = 1.0;
      j->result = std::move(result);
      ++counters_.done;
    } else {
      j->state = "failed";
      j->error = error;
      ++counters_.failed;
    }
    busy_ = false;
  }
}

json ImuJobs::status_json(const Job& j) const {
  const auto end = j.state == "running" ? std::chrono::steady_clock::now() : j.ended;
  const double elapsed = j.state == "queued" ? 0.0 : std::chrono::duration<double>(end - j.started).count();
  json s = {{"id", j.id},           {"kind", j.kind},         {"state", j.state},     {"stage", j.stage},
            {"progress", j.progress}, {"created_ts", j.created_ts}, {"elapsed_s", elapsed}, {"inputs", j.inputs},
            {"warnings", j.warnings}};
  if (j.state == "done") s["result"] = j.result;
  if (j.state == "failed") s["error"] = j.error;
  return s;
}

std::optional<json> ImuJobs::job(std::int64_t id) const {
  std::lock_guard lock(mu_);
  for (const auto& j : jobs_)
    if (j->id == id) return status_json(*j);
  return std::nullopt;
}

json ImuJobs::kept_ids() const {
  std::lock_guard lock(mu_);
  json ids = json::array();
  for (const auto& j : jobs_) ids.push_back(j->id);
  return ids;
}

ImuJobs::Counters ImuJobs::counters() const {
  std::lock_guard lock(mu_);
  return counters_;
}

bool ImuJobs::running() const {
  std::lock_guard lock(mu_);
  return busy_;
}

}  // namespace uwbfuse::imu
