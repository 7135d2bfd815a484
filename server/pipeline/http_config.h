#pragma once
// The "http" field of the serve configuration file (docs/configuration.md): the network limits,
// access and log settings that `serve` also takes as flags. Each field is the flag's name in
// snake_case (--max-header-bytes -> max_header_bytes; the two timeouts carry the unit, _s, like
// every duration in the file). A flag given on the command line wins over the field.
// The ranges below are the one definition both the file and the flags are checked against.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace uwbfuse::pipeline {

// A whole-number setting: its flag, its field in "http", its range and unit (for the messages).
struct UintSetting {
  const char* flag;
  const char* field;
  std::uint64_t min, max;
  const char* unit;
};

namespace http_settings {
inline constexpr UintSetting kMaxHeaderBytes{"max-header-bytes", "max_header_bytes", 1024, 1 << 20, "bytes"};
inline constexpr UintSetting kMaxBodyBytes{"max-body-bytes", "max_body_bytes", 1, 1u << 30, "bytes"};
inline constexpr UintSetting kMaxUploadBytes{"max-upload-bytes", "max_upload_bytes", 1, 1u << 30, "bytes"};
inline constexpr UintSetting kWsMaxMessageBytes{"ws-max-message-bytes", "ws_max_message_bytes", 64, 1 << 20, "bytes"};
inline constexpr UintSetting kReadTimeout{"read-timeout", "read_timeout_s", 1, 3600, "s"};
inline constexpr UintSetting kWsIdleTimeout{"ws-idle-timeout", "ws_idle_timeout_s", 1, 3600, "s"};
inline constexpr UintSetting kMaxConnections{"max-connections", "max_connections", 1, 100000, "connections"};
inline constexpr UintSetting kMaxConnectionsPerAddress{"max-connections-per-address", "max_connections_per_address", 1,
                                                       100000, "connections"};
inline constexpr UintSetting kIoThreads{"io-threads", "io_threads", 1, 64, "threads"};
inline constexpr UintSetting kRestWorkers{"rest-workers", "rest_workers", 1, 64, "threads"};
inline constexpr UintSetting kRestQueue{"rest-queue", "rest_queue", 1, 100000, "requests"};
inline constexpr UintSetting kUint[] = {kMaxHeaderBytes, kMaxBodyBytes, kMaxUploadBytes, kWsMaxMessageBytes, kReadTimeout, kWsIdleTimeout,
                                        kMaxConnections, kMaxConnectionsPerAddress, kIoThreads, kRestWorkers,
                                        kRestQueue};
inline constexpr double kMaxRateLimit = 1e6;  // requests/s
inline constexpr double kMinRateBurst = 1, kMaxRateBurst = 1e7;  // requests
inline constexpr const char* kLogLevels[] = {"debug", "info", "warn", "error", "off"};
inline constexpr const char* kLogFormats[] = {"text", "json"};
}  // namespace http_settings

// What the file set; anything unset keeps the flag's (or the built-in) default.
struct HttpConfig {
  // Keyed by UintSetting::field; only the fields the file gives.
  std::vector<std::pair<std::string, std::uint64_t>> uints;
  std::optional<double> rate_limit;  // requests/s per client address, 0 = off
  std::optional<double> rate_burst;  // requests
  std::optional<std::vector<std::string>> allow_origin;
  std::optional<bool> require_read_token;
  std::optional<std::string> log_level, log_format;
  // TLS: the PEM certificate chain and private key (relative paths: to the configuration file).
  std::optional<std::string> tls_cert, tls_key;

  std::optional<std::uint64_t> uint(const UintSetting& s) const;
};

// {"max_header_bytes": 8192, "rate_limit": 50, "allow_origin": ["https://dash.example.com"], ...}.
// Throws ConfigError naming the field (prefix `field`) and what is accepted.
HttpConfig parse_http_config(const nlohmann::json& doc, const std::string& field);
nlohmann::json to_json(const HttpConfig& c);

}  // namespace uwbfuse::pipeline
