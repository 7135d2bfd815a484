// The structured logger: levels filter, text lines split back into their fields, JSON lines parse.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <vector>

#include "server/log/logger.h"

using namespace uwbfuse;

namespace {
struct Captured {
  log::Logger logger;
  std::vector<std::string> lines;
  Captured(log::Level level, log::Format format) {
    logger.configure(level, format);
    logger.set_sink([this](std::string_view line) { lines.emplace_back(line); });
  }
};
}  // namespace

TEST_CASE("levels below the configured one are dropped", "[log]") {
  Captured c(log::Level::warn, log::Format::text);
  c.logger.log(log::Level::debug, "d");
  c.logger.log(log::Level::info, "i");
  c.logger.log(log::Level::warn, "w");
  c.logger.log(log::Level::error, "e");
  REQUIRE(c.lines.size() == 2);
  CHECK(c.lines[0].find(" warn w") != std::string::npos);
  CHECK(c.lines[1].find(" error e") != std::string::npos);
  CHECK_FALSE(c.logger.enabled(log::Level::info));
  CHECK(c.logger.enabled(log::Level::error));

  c.logger.configure(log::Level::off, log::Format::text);
  c.logger.log(log::Level::error, "nothing");
  CHECK(c.lines.size() == 2);
  c.logger.configure(log::Level::debug, log::Format::text);
  c.logger.log(log::Level::debug, "now");
  CHECK(c.lines.size() == 3);
}

TEST_CASE("JSON lines parse and carry time, level, event and fields", "[log]") {
  Captured c(log::Level::debug, log::Format::json);
  c.logger.log(log::Level::warn, "rate_limited", {{"remote", "10.0.0.7"}, {"path", "/a \"b\"\n\x01"}});
  REQUIRE(c.lines.size() == 1);
  CHECK(c.lines[0].find('\n') == std::string::npos);  // one event, one line
  const auto j = nlohmann::json::parse(c.lines[0]);
  CHECK(j.at("level") == "warn");
  CHECK(j.at("event") == "rate_limited");
  CHECK(j.at("remote") == "10.0.0.7");
  CHECK(j.at("path") == "/a \"b\"\n\x01");
  CHECK(std::regex_match(j.at("ts").get<std::string>(), std::regex(R"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z)")));
}

TEST_CASE("text values with spaces or quotes are quoted so lines split back", "[log]") {
  Captured c(log::Level::info, log::Format::text);
  c.logger.log(log::Level::info, "auth_refused", {{"remote", "::1"}, {"reason", "bad token = \"x\""}, {"empty", ""}});
  REQUIRE(c.lines.size() == 1);
  const std::string& l = c.lines[0];
  CHECK(l.find(" info auth_refused remote=::1 reason=\"bad token = \\\"x\\\"\" empty=\"\"") != std::string::npos);
}

TEST_CASE("level and format names parse; others are refused", "[log]") {
  CHECK(log::parse_level("debug") == log::Level::debug);
  CHECK(log::parse_level("error") == log::Level::error);
  CHECK_FALSE(log::parse_level("verbose"));
  CHECK(log::parse_format("json") == log::Format::json);
  CHECK_FALSE(log::parse_format("xml"));
}
