#include "server/api/fix_json.h"

#include <cmath>

namespace uwbfuse::server::api {
namespace {

nlohmann::json number(double v) {
  if (!std::isfinite(v)) return nullptr;
  return v;
}

}  // namespace

nlohmann::json fix_to_json(const FixRecord& f, std::optional<std::int64_t> id) {
  nlohmann::json j = nlohmann::json::object();
  if (id) j["id"] = *id;
  j["run"] = f.run_id;
  j["tag"] = f.tag;
  j["source"] = fusion::to_string(f.source);
  j["t"] = number(f.t);
  j["ts"] = f.ts_ms;
  j["x"] = number(f.p.x());
  j["y"] = number(f.p.y());
  j["z"] = number(f.p.z());
  j["sxx"] = number(f.sxx);
  j["syy"] = number(f.syy);
  j["szz"] = number(f.szz);
  j["sxy"] = number(f.sxy);
  j["vx"] = number(f.v.x());
  j["vy"] = number(f.v.y());
  j["vz"] = number(f.v.z());
  j["ref_point"] = f.ref_point >= 0 ? nlohmann::json(f.ref_point) : nlohmann::json(nullptr);
  j["err"] = number(f.err);
  j["quality"] = fusion::to_string(f.quality);
  return j;
}

std::string fix_message(const FixRecord& f) {
  nlohmann::json j = fix_to_json(f);
  j["type"] = "fix";
  if (f.provisional) j["provisional"] = true;
  // Replace invalid UTF-8 in a tag name rather than throwing on the hot path.
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::optional<fusion::FixSource> parse_fix_source(std::string_view s) {
  if (s == "uwb") return fusion::FixSource::Uwb;
  if (s == "fused") return fusion::FixSource::Fused;
  return std::nullopt;
}

}  // namespace uwbfuse::server::api
