#pragma once
// The "storage" field of the serve configuration file (docs/configuration.md): retention per table
// and a size quota for the database file. `serve` options (--retain-*, --db-max-mb) override it.
#include <cstdint>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "server/store/retention.h"

namespace uwbfuse::pipeline {

inline constexpr double kMaxRetainedDays = 36500;            // 100 years
inline constexpr std::int64_t kMaxRetainedRows = 1'000'000'000'000'000;  // 1e15
inline constexpr double kMaxDbMb = 1e9;                      // MiB (about 1 PiB)

struct StorageConfig {
  server::store::RetentionOptions retention;  // 0 = keep everything
  double max_db_mb = 0;                       // MiB; 0 = no quota
  std::uint64_t max_db_bytes() const { return static_cast<std::uint64_t>(max_db_mb * 1024.0 * 1024.0); }
};

// {"retention": {"fixes": {"days": 30, "rows": 50000000}, "measurements": {"days": 7}},
//  "max_db_mb": 20000}. Throws ConfigError naming the field (prefix `field`).
StorageConfig parse_storage_config(const nlohmann::json& doc, const std::string& field);
nlohmann::json to_json(const StorageConfig& c);

}  // namespace uwbfuse::pipeline
