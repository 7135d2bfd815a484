#include "server/pipeline/storage_config.h"

#include <nlohmann/json.hpp>

#include "server/pipeline/config_fields.h"

namespace uwbfuse::pipeline {
namespace {

using config_fields::Fields;
using nlohmann::json;

server::store::TableRetention table(const json& obj, const std::string& field) {
  const Fields f(obj, field, {"days", "rows"});
  server::store::TableRetention t;
  t.max_age_days = f.number("days", 0, 0, kMaxRetainedDays);
  t.max_rows = f.integer("rows", 0, 0, kMaxRetainedRows);
  return t;
}

json to_json(const server::store::TableRetention& t) { return {{"days", t.max_age_days}, {"rows", t.max_rows}}; }

}  // namespace

StorageConfig parse_storage_config(const json& doc, const std::string& field) {
  StorageConfig c;
  const Fields f(doc, field, {"retention", "max_db_mb"});
  if (f.has("retention")) {
    const Fields r(f.at("retention"), f.field("retention"), {"fixes", "measurements"});
    if (r.has("fixes")) c.retention.fixes = table(r.at("fixes"), r.field("fixes"));
    if (r.has("measurements")) c.retention.measurements = table(r.at("measurements"), r.field("measurements"));
  }
  c.max_db_mb = f.number("max_db_mb", 0, 0, kMaxDbMb);
  return c;
}

json to_json(const StorageConfig& c) {
  return {{"retention", {{"fixes", to_json(c.retention.fixes)}, {"measurements", to_json(c.retention.measurements)}}},
          {"max_db_mb", c.max_db_mb}};
}

}  // namespace uwbfuse::pipeline
