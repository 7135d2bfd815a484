#include "server/cli/serve_storage.h"

#include <algorithm>
#include <cstdint>

namespace uwbfuse::cli {
namespace {

std::int64_t take_rows(Args& args, std::string_view name, std::int64_t fallback) {
  const std::uint64_t rows = args.take_uint(name, static_cast<std::uint64_t>(std::max<std::int64_t>(fallback, 0)));
  if (rows > static_cast<std::uint64_t>(pipeline::kMaxRetainedRows))
    throw UsageError("--" + std::string(name) + ": at most " + std::to_string(pipeline::kMaxRetainedRows) +
                     " rows (0 = no limit), got " + std::to_string(rows));
  return static_cast<std::int64_t>(rows);
}

}  // namespace

pipeline::StorageConfig take_storage_options(Args& args, pipeline::StorageConfig from_file) {
  pipeline::StorageConfig c = from_file;
  auto& r = c.retention;
  r.fixes.max_age_days = args.take_double("retain-fixes-days", r.fixes.max_age_days, 0, pipeline::kMaxRetainedDays);
  r.fixes.max_rows = take_rows(args, "retain-fixes-rows", r.fixes.max_rows);
  r.measurements.max_age_days =
      args.take_double("retain-measurements-days", r.measurements.max_age_days, 0, pipeline::kMaxRetainedDays);
  r.measurements.max_rows = take_rows(args, "retain-measurements-rows", r.measurements.max_rows);
  c.max_db_mb = args.take_double("db-max-mb", c.max_db_mb, 0, pipeline::kMaxDbMb);
  return c;
}

}  // namespace uwbfuse::cli
