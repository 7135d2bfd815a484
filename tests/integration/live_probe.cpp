#include "live_probe.h"

#include <stdlib.h>

#include <catch2/catch.hpp>

#include "loopback_client.h"

namespace uwbfuse::test {

nlohmann::json health(int port) { return nlohmann::json::parse(http_get(port, "/api/v1/health").body); }

nlohmann::json source_named(const nlohmann::json& h, const std::string& name) {
  for (const auto& s : h.at("sources"))
    if (s.at("name") == name) return s;
  FAIL("no source " << name << " in " << h.dump());
  return {};
}

std::size_t fix_count(int port, const std::string& source, const std::string& tag) {
  const auto r = http_get(port, "/api/v1/fixes?source=" + source + (tag.empty() ? "" : "&tag=" + tag) + "&limit=10000");
  REQUIRE(r.status == 200);
  return nlohmann::json::parse(r.body).at("fixes").size();
}

}  // namespace uwbfuse::test
