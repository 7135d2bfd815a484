#pragma once
// What `serve` runs on when real devices are attached: anchors, tags, reference points and the
// sources, from a JSON configuration file (docs/configuration.md documents every field) and/or
// `--uwb PARSER@TRANSPORT` / `--imu PARSER@TRANSPORT` options. Unknown fields and bad values are
// a ConfigError naming the field and saying what is accepted.
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "drivers/measurement.h"
#include "drivers/transport/backoff.h"
#include "fusion/survey/moved_anchor_monitor.h"
#include "server/pipeline/shard.h"
#include "server/pipeline/antenna_delays.h"
#include "server/pipeline/http_config.h"
#include "server/pipeline/storage_config.h"
#include "server/pipeline/tag_settings.h"

namespace uwbfuse::pipeline {

struct ConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

enum class SourceRole { Uwb, Imu, Any };

struct SourceConfig {
  std::string name;        // unique, e.g. "uwb0"
  std::string parser;      // drivers/parsers/parser_registry.h name
  std::string transport;   // drivers/transport/transport_spec.h address
  std::string tag = "T0";  // IMU and DWM1001 parsers: the tag the device rides on
  int rate_hz = 0;         // sc-ahrs-100d2: output rate to set on connect, Hz (0 = leave as is)
  double min_latency_s = 0.0;  // known minimum device->PC latency, subtracted by the clock aligner
  SourceRole role = SourceRole::Any;
  // IMU parsers: the `calibrate-imu` files applied to this device's samples (both or neither;
  // "calibration": "DIR" names DIR/acc.calib and DIR/gyro.calib). Empty = uncalibrated.
  std::string acc_calib, gyro_calib;
  // Connected but no byte for this long (s): the source is `silent`; TCP and serial sources are
  // then reconnected after as long again (a half-open connection never recovers). 0 = never.
  double silent_after_s = 5.0;
};

struct NamedPoint {
  std::string name;
  fusion::Vec3 p = fusion::Vec3::Zero();  // metres
};

struct LiveConfig {
  std::vector<drivers::AnchorPosition> anchors;  // default: the reference experiment's
  // m, the 1-sigma of each anchor's x, y, z where the file gives one ("anchors[].sigma", e.g. from
  // `uwbfuse survey`), by anchor id. Stored with the run's configuration; the estimator does not
  // use it (it takes the anchors as exact).
  std::map<std::string, fusion::Vec3> anchor_sigma;
  std::vector<std::string> tags;                 // default: {"T0"}
  // The site's mirror policy, the default of every tag (fusion::TagConfig): the side of the
  // anchors' plane a track starts on, and the floor's height in the anchors' frame, m.
  fusion::PlaneSide anchor_plane_side = fusion::PlaneSide::Floor;
  double floor_z = 0.0;
  // Per tag, what its "tags[i]" entry sets on top of the site's default: lever_arm, anchor_bias,
  // anchor_plane_side, tag_height, imu (server/pipeline/tag_settings.h). One entry per listed tag.
  std::map<std::string, TagSettings> tag_settings;
  std::vector<NamedPoint> reference_points;      // default: the reference experiment's nine
  std::vector<SourceConfig> sources;
  drivers::transport::BackoffPolicy reconnect;
  std::size_t queue_capacity = 16384;    // measurements between readers and the fusion thread
  std::size_t reorder_capacity = 2048;   // measurements waiting to be put in time order
  double reorder_window_s = 0.1;         // how long a measurement waits for older ones, s
  // Range epochs also fixed on arrival, before the window, and published on MQTT as provisional
  // (docs/mqtt.md); --provisional-fixes sets it.
  bool provisional_fixes = false;
  std::optional<std::string> listen;     // "127.0.0.1:8080"; --listen wins
  std::optional<std::string> db;         // database path; --db wins
  std::optional<std::string> mqtt;       // a broker to publish to (docs/mqtt.md); --mqtt wins
  std::optional<std::string> site;       // the site's name in MQTT topics; --site wins
  Shard shard;                           // the tags this instance fuses (docs/scale-out.md); --shard wins
  // `allan --out-json` files whose densities replace the EKF's process noise, in order (say, one
  // for the gyroscope, one for the accelerometer). Empty = the built-in (paper) noise.
  std::vector<std::string> noise;
  StorageConfig storage;                 // retention and size quota; --retain-* / --db-max-mb win
  HttpConfig http;                       // network limits, access, logs; the same `serve` flags win
  fusion::survey::MovedAnchorConfig anchor_monitor;  // the moved-anchor alarm (anchor_monitor_config.h)
  // The devices' antenna delays (antenna_delays.h); those stored in the database win at start.
  AntennaDelays antenna_delays;
};

// Parses a configuration document; `origin` (the file name) prefixes error messages. Checks each
// field; call check_live_config on the result once any command-line sources are added.
// Empty when `site` can name the site in MQTT topics, else what is wrong with it.
std::string site_name_problem(const std::string& site);

LiveConfig parse_live_config(const nlohmann::json& doc, const std::string& origin);
// Reads and parses a file. Throws ConfigError (unreadable file, bad JSON with its line, bad field).
// Relative calibration and noise paths are taken relative to the file's folder.
LiveConfig load_live_config(const std::string& path);
// The defaults above, with the reference experiment's anchors and points.
LiveConfig default_live_config();

// `serve --calib-dir DIR`: DIR/acc.calib and DIR/gyro.calib for every IMU source without its own.
void set_default_calibration_dir(LiveConfig& c, const std::string& dir);
// True for the parsers of IMUs (their samples are calibrated).
bool is_imu_parser(const std::string& parser);

// "trek1000@serial:/dev/ttyACM0" for `--uwb` / `--imu`. The name is role + index ("uwb0").
SourceConfig parse_source_option(const std::string& text, SourceRole role, int index);

// Checks the parser name, the transport address and the role; throws ConfigError naming `field`.
void check_source(const SourceConfig& s, const std::string& field);
// Checks the whole configuration (unique source names, IMU tags among the tags, ...).
void check_live_config(const LiveConfig& c, const std::string& origin);

const char* to_string(SourceRole r);

// The estimator's settings of a tag the file does not list: `base` (the built-in TagConfig, with
// the noise files applied) with the site's anchor_plane_side and floor_z.
fusion::TagConfig site_tag_config(const LiveConfig& c, fusion::TagConfig base);
// Each listed tag's settings: `site` (site_tag_config) with its "tags[i]" entry applied.
std::map<std::string, fusion::TagConfig> listed_tag_configs(const LiveConfig& c, const fusion::TagConfig& site);

// The effective configuration as a document parse_live_config reads back (stored with the run).
nlohmann::json to_json(const LiveConfig& c);

}  // namespace uwbfuse::pipeline
